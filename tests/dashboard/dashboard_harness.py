"""Runs `jointctl dashboard` and headless Chromium pages on it (tests/dashboard, bench/dashboard).

Exit code 77 (ctest's SKIP_RETURN_CODE) when Chromium, chromedriver or Selenium is missing.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import threading
import time
import urllib.request

SKIP = 77


def need_browser():
    """Selenium's Chrome driver, or exit 77 saying what is missing."""
    missing = [p for p in ("chromium", "chromedriver") if shutil.which(p) is None]
    try:
        from selenium import webdriver  # noqa: F401
    except ImportError:
        missing.append("python3-selenium")
    if missing:
        print("SKIP: the browser test needs " + ", ".join(missing) +
              " (Debian packages chromium chromium-driver python3-selenium; scripts/bootstrap.sh)")
        sys.exit(SKIP)


class Server:
    """`jointctl --sil N [--fd] dashboard --port P`, its URL read from its first line."""

    def __init__(self, jointctl, joints=1, port=0, fd=True, cwd=None, extra=()):
        argv = [jointctl, "--sil", str(joints)] + (["--fd"] if fd else []) + \
            ["dashboard", "--port", str(port)] + list(extra)
        self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, cwd=cwd)
        line = self.proc.stdout.readline()
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        if not m:
            err = self.proc.stderr.read()
            raise SystemExit(f"FAIL: jointctl dashboard did not start: {line!r} {err!r}")
        self.port = int(m.group(1))
        self.url = f"http://127.0.0.1:{self.port}/"
        # stderr as it comes (what the dashboard reports doing, e.g. disabling a joint).
        self._err = []
        self._reader = threading.Thread(target=lambda: self._err.extend(self.proc.stderr),
                                        daemon=True)
        self._reader.start()

    def err(self):
        """What it wrote on stderr so far."""
        return "".join(self._err)

    def stop(self):
        """SIGTERM, then what it wrote on stderr."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._reader.join(timeout=10)
        return self.err()


def first_status(url, timeout=5.0):
    """The first status event of a fresh event stream (this client counts as a page meanwhile)."""
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    with opener.open(url + "events", timeout=timeout) as stream:
        event = None
        for raw in stream:
            line = raw.decode().rstrip("\n")
            if line.startswith("event: "):
                event = line[7:]
            elif line.startswith("data: ") and event == "s":
                return json.loads(line[6:])
    raise SystemExit("FAIL: the event stream ended without a status")


def browser(width=1400, height=1000):
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    o = Options()
    # Nothing in the background beyond the page: a loaded 2-core machine starts it faster.
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--no-proxy-server",
              "--disable-dev-shm-usage", f"--window-size={width},{height}", "--no-first-run",
              "--disable-extensions", "--disable-background-networking",
              "--disable-component-update", "--disable-default-apps", "--disable-sync",
              "--mute-audio"):
        o.add_argument(a)
    o.binary_location = shutil.which("chromium")
    return webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=o)


_t0 = time.monotonic()


def wait(what, predicate, timeout=15.0, period=0.1):
    """Polls predicate() until it is truthy; fails naming `what` after `timeout` s."""
    print(f"{time.monotonic() - _t0:6.1f} s  waiting: {what}", flush=True)
    end = time.monotonic() + timeout
    last = None
    while time.monotonic() < end:
        try:
            last = predicate()
        except Exception as e:  # a page still loading
            last = e
        if last and not isinstance(last, Exception):
            return last
        time.sleep(period)
    raise SystemExit(f"FAIL: {what} (after {timeout} s; last: {last!r})")


def act(driver, element_id, value=None):
    """Types `value` into the element (if given), or clicks it: one round trip to the page."""
    if value is None:
        driver.execute_script("document.getElementById(arguments[0]).click()", element_id)
    else:
        driver.execute_script(
            "const e = document.getElementById(arguments[0]); e.value = arguments[1];"
            "e.dispatchEvent(new Event('change'));", element_id, value)


def text(driver, element_id):
    """The element's text as shown (one round trip to the page, not two)."""
    return driver.execute_script(
        "return document.getElementById(arguments[0]).innerText.trim()", element_id)


def js(driver, script):
    return driver.execute_script("return " + script)


def fail(message):
    raise SystemExit("FAIL: " + message)


def out_dir(path):
    os.makedirs(path, exist_ok=True)
    return path
