"""Who may talk to `jointctl dashboard` (no browser needed): a non-loopback --bind is refused
without --remote; on loopback a request whose Host header is not the loopback address is
refused (DNS rebinding); with --remote every request needs the printed token; bad requests get
clear errors (unknown joint, not-a-number setpoint, enable with no page open).
"""
import argparse
import os
import re
import subprocess
import sys
import urllib.error
import urllib.parse
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dashboard_harness as h  # noqa: E402

OPENER = urllib.request.build_opener(urllib.request.ProxyHandler({}))


def get(url, headers=None, data=None):
    """(status, body) of a request."""
    req = urllib.request.Request(url, headers=headers or {},
                                 data=urllib.parse.urlencode(data).encode() if data else None)
    try:
        with OPENER.open(req, timeout=10) as r:
            return r.status, r.read().decode()
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--jointctl", required=True)
    a = ap.parse_args()

    r = subprocess.run([a.jointctl, "--sil", "1", "dashboard", "--bind", "0.0.0.0", "--port", "0"],
                       capture_output=True, text=True, timeout=30)
    if r.returncode == 0 or "--remote" not in r.stderr:
        h.fail(f"a non-loopback bind without --remote: exit {r.returncode}, {r.stderr!r}")

    server = h.Server(a.jointctl, joints=1)
    try:
        status, _ = get(server.url, {"Host": "attacker.example:" + str(server.port)})
        if status != 403:
            h.fail(f"a foreign Host header got {status}")
        status, body = get(server.url)
        if status != 200 or "tjc dashboard" not in body:
            h.fail(f"the page on loopback: {status}")
        status, body = get(server.url + "api/state", data={"node": "7", "op": "enable"})
        if status != 400 or "no joint '7'" not in body:
            h.fail(f"an unknown joint: {status} {body}")
        status, body = get(server.url + "api/setpoint", data={"node": "1", "value": "nan"})
        if '"ok":false' not in body or "not a number" not in body:
            h.fail(f"a NaN setpoint: {body}")
        status, body = get(server.url + "api/state", data={"node": "1", "op": "enable"})
        if "no page is open" not in body:
            h.fail(f"enable with no page open: {body}")
    finally:
        server.stop()

    # --remote on all addresses: the token printed in the URL, needed on every request.
    p = subprocess.Popen([a.jointctl, "--sil", "1", "dashboard", "--bind", "0.0.0.0", "--remote",
                          "--port", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        line = p.stdout.readline()
        m = re.search(r"http://0\.0\.0\.0:(\d+)/\?token=([0-9a-f]{32})", line)
        if not m:
            h.fail("--remote printed no URL with a 128-bit token: " + line)
        base = f"http://127.0.0.1:{m.group(1)}/"
        for url, headers, want in ((base, {}, 403), (base + "?token=" + "0" * 32, {}, 403),
                                   (base + "?token=" + m.group(2), {}, 200),
                                   (base + "api/params?node=1", {"X-Tjc-Token": m.group(2)}, 200)):
            status, _ = get(url, headers)
            if status != want:
                h.fail(f"{url} {headers}: {status}, want {want}")
    finally:
        p.terminate()
        p.wait(timeout=10)
    print("ok")


if __name__ == "__main__":
    main()
