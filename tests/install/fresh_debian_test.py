#!/usr/bin/env python3
"""The Debian packages on a fresh Debian 12: a minimal bookworm root made by debootstrap, the
packages CPack makes (cmake/Install.cmake) installed in it by apt-get, which downloads their
dependencies from Debian, then the installed tools and Python package run in that root:

- `jointctl --help`, and `jointctl --sil 1 latency` (the installed binary's whole stack);
- `joint_sil --scenario torque-step` (a short run; its metrics printed), and `joint_sil --plot`
  refused with a clear error, as matplotlib is only recommended and not installed;
- `python3 -c "import tjc"` from /usr/lib/python3/dist-packages, and a SIL echo from Python;
- `apt-get remove` of both leaves none of their files or folders (python3-tjc's maintainer scripts
  byte-compile it and clean up, as dh_python3's do).

Needs root (debootstrap, chroot, a private mount namespace), debootstrap, unshare, and the
Debian mirror of the host's apt sources (or TJC_DEBIAN_MIRROR); without one of them it prints
why and exits 77, which ctest counts as skipped (`ctest -V -R install.fresh_debian` shows the
reason). debootstrap's downloads are kept in CACHE_DIR for the next run.

    fresh_debian_test.py BUILD_DIR WORK_DIR CACHE_DIR
"""
import glob
import os
import shutil
import subprocess
import sys
import time
import urllib.error
import urllib.request
from typing import List, Optional, Tuple

SKIP = 77
SUITE = "bookworm"
T0 = float(os.environ.get("TJC_FRESH_T0", time.monotonic()))


def step(message: str) -> None:
    print(f"[{time.monotonic() - T0:6.1f} s] {message}", flush=True)


def skip(reason: str) -> None:
    print(f"SKIP: {reason}", flush=True)
    sys.exit(SKIP)


def run(*cmd: str, check: bool = True, quiet: bool = False) -> subprocess.CompletedProcess:
    p = subprocess.run(cmd, capture_output=True, text=True)
    if check and p.returncode != 0:
        sys.exit(f"FAIL: {' '.join(cmd)}: exit {p.returncode}\n{p.stdout[-4000:]}\n"
                 f"{p.stderr[-4000:]}")
    if not quiet:
        for line in (p.stdout + p.stderr).splitlines()[-3:]:
            print(f"    {line}")
    return p


def check(ok: bool, message: str) -> None:
    if not ok:
        sys.exit(f"FAIL: {message}")
    print(f"ok: {message}", flush=True)


def apt_sources() -> List[Tuple[str, List[str], List[str]]]:
    """The host's Debian 12 sources: (URI, suites, components) of each "deb" entry of a bookworm
    suite, from sources.list (one-line) and sources.list.d/*.sources (deb822)."""
    found = []
    for path in ["/etc/apt/sources.list"] + sorted(glob.glob("/etc/apt/sources.list.d/*.list")):
        if not os.path.exists(path):
            continue
        for line in open(path, encoding="utf-8"):
            words = line.split("#", 1)[0].split()
            if len(words) >= 4 and words[0] == "deb" and not words[1].startswith("["):
                found.append((words[1], [words[2]], words[3:]))
    for path in sorted(glob.glob("/etc/apt/sources.list.d/*.sources")):
        for stanza in open(path, encoding="utf-8").read().split("\n\n"):
            fields = {}
            for line in stanza.splitlines():
                if ":" in line and not line.startswith(("#", " ")):
                    k, v = line.split(":", 1)
                    fields[k.strip().lower()] = v.split()
            if "deb" in fields.get("types", []) and fields.get("enabled", ["yes"]) != ["no"]:
                for uri in fields.get("uris", []):
                    found.append((uri, fields.get("suites", []), fields.get("components", [])))
    return [(u, [s for s in suites if s.startswith(SUITE)], c)
            for u, suites, c in found if any(s.startswith(SUITE) for s in suites)]


def reachable(uri: str, suite: str) -> Optional[str]:
    """None when the mirror answers for the suite's Release file, else why not."""
    url = f"{uri.rstrip('/')}/dists/{suite}/Release"
    try:
        with urllib.request.urlopen(url, timeout=30) as r:
            r.read(64)
        return None
    except (urllib.error.URLError, OSError) as e:
        return f"{url}: {e}"


def mounts_under(root: str) -> List[str]:
    real = os.path.realpath(root)
    with open("/proc/self/mounts", encoding="utf-8") as f:
        points = [line.split()[1] for line in f]
    return [p for p in points if p == real or p.startswith(real + "/")]


def remove_root(root: str) -> None:
    # The chroot's mounts live in the child's private namespace and end with it; never delete a
    # tree that has a mount under it (a bound /dev would take the host's device nodes with it).
    left = mounts_under(root)
    if left:
        sys.exit(f"FAIL: mounts left under {root}: {left}; not deleting it")
    if os.path.exists(root):
        shutil.rmtree(root)


def inside(root: str, debs: List[str]) -> int:
    """Run in a private mount namespace (unshare --mount): debootstrap, apt-get, the checks."""
    env_cmd = ["/usr/sbin/chroot", root, "/usr/bin/env", "-i", "PATH=/usr/sbin:/usr/bin:/sbin:/bin",
               "HOME=/root", "LANG=C.UTF-8", "DEBIAN_FRONTEND=noninteractive"]
    run("mount", "-t", "proc", "proc", os.path.join(root, "proc"))
    run("mount", "-t", "devpts", "-o", "newinstance,ptmxmode=666", "devpts",
        os.path.join(root, "dev/pts"))

    step("apt-get update in the new root")
    run(*env_cmd, "apt-get", "update", "-q")
    names = [os.path.basename(d) for d in debs]
    step(f"apt-get install {' '.join(names)} (dependencies from Debian)")
    p = run(*env_cmd, "apt-get", "install", "-y", "-q", "--no-install-recommends",
            *[f"/tmp/debs/{n}" for n in names], quiet=True)
    newly = [line.split()[2].split(":")[0] for line in p.stdout.splitlines()
             if line.startswith("Setting up ")]
    print(f"    apt set up {len(newly)} packages: {' '.join(sorted(newly))}")
    for name in ("tjc-tools", "python3-tjc", "python3-numpy", "libtomlplusplus3", "libsocketcan2"):
        status = run(*env_cmd, "dpkg-query", "-W", "-f", "${Status}", name, check=False,
                     quiet=True).stdout
        check(status == "install ok installed", f"dpkg: {name} installed ({status})")

    step("the installed tools")
    out = run(*env_cmd, "jointctl", "--help", quiet=True).stdout
    check("latency" in out and "Usage" in out, "jointctl --help prints its subcommands")
    out = run(*env_cmd, "jointctl", "--sil", "1", "latency", "-c", "20", quiet=True).stdout
    check("20 of 20 answered" in out, f"jointctl --sil 1 latency: {out.strip()}")
    out = run(*env_cmd, "joint_sil", "--scenario", "torque-step", "--duration", "0.3",
              quiet=True).stdout
    check("rms" in out.lower(), "joint_sil --scenario torque-step --duration 0.3 prints metrics")
    print("\n".join(f"    {line}" for line in out.strip().splitlines()[-4:]))
    p = run(*env_cmd, "joint_sil", "--scenario", "torque-step", "--duration", "0.3", "--quiet",
            "--plot", "/tmp/sil.png", check=False, quiet=True)
    check(p.returncode != 0 and "apt install python3-matplotlib" in p.stderr,
          f"joint_sil --plot without matplotlib (only recommended) fails naming it: "
          f"exit {p.returncode}, {p.stderr.strip()[-200:]!r}")

    step("the installed Python package")
    out = run(*env_cmd, "python3", "-c",
              "import tjc; print(tjc.__file__); "
              "print(round(tjc.Bus.sil(nodes=[1]).joint(1).echo()))", quiet=True).stdout.split()
    check(out[0] == "/usr/lib/python3/dist-packages/tjc/__init__.py", f"import tjc: {out[0]}")
    check(float(out[1]) > 0, f"a SIL echo from the installed tjc: {out[1]} us")

    step("apt-get remove tjc-tools python3-tjc")
    run(*env_cmd, "apt-get", "remove", "-y", "-q", "tjc-tools", "python3-tjc", quiet=True)
    left = [p for p in ("usr/bin/jointctl", "usr/share/tjc", "usr/share/doc/tjc-tools",
                        "usr/lib/python3/dist-packages/tjc", "usr/share/doc/python3-tjc")
            if os.path.lexists(os.path.join(root, p))]
    check(not left, f"nothing of either package is left ({left})")
    return 0


def main() -> int:
    if len(sys.argv) == 4 and sys.argv[1] == "--inside":
        return inside(sys.argv[2], sys.argv[3].split(","))
    if len(sys.argv) != 4:
        sys.exit(__doc__.rsplit("\n\n", 1)[-1])
    build, work, cache = (os.path.abspath(a) for a in sys.argv[1:])

    if os.geteuid() != 0:
        skip("not root (debootstrap and chroot need root)")
    for tool in ("debootstrap", "unshare", "chroot", "cpack"):
        if shutil.which(tool) is None:
            skip(f"{tool} is not installed (scripts/bootstrap.sh installs debootstrap)")
    mirror = os.environ.get("TJC_DEBIAN_MIRROR")
    sources = apt_sources()
    if mirror:
        sources = [(mirror, [SUITE], ["main"])]
    if not sources:
        skip(f"no Debian {SUITE} source in the host's apt sources (set TJC_DEBIAN_MIRROR)")
    mirror = sources[0][0]
    why = reachable(mirror, SUITE)
    if why:
        skip(f"the network: the Debian mirror does not answer ({why})")

    root = os.path.join(work, "root")
    remove_root(root)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(os.path.join(work, "debs"))
    os.makedirs(cache, exist_ok=True)

    step("cpack: the Debian packages")
    run("cpack", "--config", os.path.join(build, "CPackConfig.cmake"), "-B",
        os.path.join(work, "debs"))
    debs = sorted(glob.glob(os.path.join(work, "debs", "*.deb")))
    check(len(debs) == 2, f"cpack made two packages: {[os.path.basename(d) for d in debs]}")

    step(f"debootstrap --variant=minbase {SUITE} (packages cached in {cache})")
    run("unshare", "--mount", "--propagation", "private", "--", "debootstrap",
        "--variant=minbase", f"--cache-dir={cache}", SUITE, root, mirror)
    check(os.path.exists(os.path.join(root, "etc/debian_version")), "a minimal Debian root")
    with open(os.path.join(root, "etc/debian_version"), encoding="utf-8") as f:
        version = f.read().strip()
    check(version.startswith("12"), f"it is Debian 12 ({version})")
    # What a fresh install's apt sees: the host's bookworm sources (updates, security).
    with open(os.path.join(root, "etc/apt/sources.list"), "w", encoding="utf-8") as f:
        for uri, suites, components in sources:
            for suite in suites:
                f.write(f"deb {uri} {suite} {' '.join(components)}\n")
    shutil.copy("/etc/resolv.conf", os.path.join(root, "etc/resolv.conf"))
    os.makedirs(os.path.join(root, "tmp/debs"), exist_ok=True)
    for d in debs:
        shutil.copy(d, os.path.join(root, "tmp/debs"))

    p = subprocess.run(["unshare", "--mount", "--propagation", "private", "--", sys.executable,
                        os.path.abspath(__file__), "--inside", root, ",".join(debs)],
                       env=dict(os.environ, TJC_FRESH_T0=str(T0)))
    if p.returncode != 0:
        print(f"FAIL: the checks in the new root (exit {p.returncode}); the root is kept: {root}")
        return 1
    remove_root(root)
    shutil.rmtree(work)
    step("done: both packages install on a fresh Debian 12 and run")
    return 0


if __name__ == "__main__":
    sys.exit(main())
