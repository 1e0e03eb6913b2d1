#!/usr/bin/env python3
"""The Debian packages CPack makes (cmake/Install.cmake), checked as far as this machine can:

- their control fields (name, architecture, the shared libraries' packages in Depends),
- their contents: the tools, the plot scripts, the DBCs, the Python package, each package's
  copyright; every path under /usr; no file in both packages (dpkg would refuse the second);
  binaries stripped,
- every dependency in Debian 12's archive (apt-cache madison), and `apt-get install --simulate`
  of both .deb files: apt resolves them and would install both,
- both unpacked (dpkg-deb -x) into a temporary root and run from there: jointctl --help,
  joint_sil --plot finding its plot script in the unpacked share/tjc/plot, import tjc.

The install on a fresh Debian 12 (dependencies downloaded, maintainer scripts run, removal) is
tests/install/fresh_debian_test.py. Not proven here or there: lintian's checks.

    deb_test.py BUILD_DIR WORK_DIR
"""
import os
import shutil
import subprocess
import sys


def run(*cmd, env=None, cwd=None):
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
    return p.stdout


def fields(deb):
    out = {}
    for line in run("dpkg-deb", "--field", deb).splitlines():
        if line[:1] not in (" ", "") and ":" in line:
            k, v = line.split(":", 1)
            out[k] = v.strip()
    return out


def contents(deb):
    """The regular files and symlinks (not directories) of a .deb, as absolute paths."""
    files = []
    for line in run("dpkg-deb", "--contents", deb).splitlines():
        parts = line.split()
        if not parts[0].startswith("d"):
            files.append(parts[5].lstrip("."))
    return files


def check(ok, message):
    if not ok:
        sys.exit(f"FAIL: {message}")
    print(f"ok: {message}")


def main():
    build, work = sys.argv[1], sys.argv[2]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    run("cpack", "--config", os.path.join(build, "CPackConfig.cmake"), "-B", work, cwd=build)
    debs = {fields(os.path.join(work, f))["Package"]: os.path.join(work, f)
            for f in os.listdir(work) if f.endswith(".deb")}
    check(sorted(debs) == ["python3-tjc", "tjc-tools"],
          f"cpack made tjc-tools and python3-tjc: {sorted(debs)}")

    tools, python = fields(debs["tjc-tools"]), fields(debs["python3-tjc"])
    for f in (tools, python):
        check(f["Architecture"] == "amd64", f"{f['Package']}: Architecture amd64")
        depends = [d.split()[0] for d in f["Depends"].split(",")]
        # dpkg-shlibdeps found the libraries' packages: a binary package without them would
        # install and then fail to start.
        for lib in ("libc6", "libstdc++6", "libtomlplusplus3", "libsocketcan2"):
            check(lib in depends, f"{f['Package']}: Depends names {lib} ({f['Depends']})")
    check("python3-numpy" in python["Depends"], "python3-tjc depends on python3-numpy")
    check("python3-matplotlib" in tools.get("Recommends", ""), "tjc-tools recommends matplotlib")
    info = run("dpkg-deb", "--info", debs["python3-tjc"])
    for script in ("postinst", "prerm"):
        check(f" {script} " in info and "#!/bin/sh" in info, f"python3-tjc has a {script} script")

    files = {name: contents(deb) for name, deb in debs.items()}
    for name, paths in files.items():
        outside = [p for p in paths if not p.startswith("/usr/")]
        check(not outside, f"{name}: every file under /usr ({outside[:3]})")
        copyright = f"/usr/share/doc/{name}/copyright"
        check(copyright in paths, f"{name}: {copyright}")
    for p in ("/usr/bin/jointctl", "/usr/bin/joint_sil", "/usr/bin/can_replay",
              "/usr/bin/hil_bench",
              "/usr/share/tjc/plot/plot_sil.py", "/usr/share/tjc/plot/plot_run.py",
              "/usr/share/tjc/plot/plot_replay.py", "/usr/share/tjc/dbc/joint_protocol.dbc"):
        check(p in files["tjc-tools"], f"tjc-tools ships {p}")
    check("/usr/lib/python3/dist-packages/tjc/__init__.py" in files["python3-tjc"],
          "python3-tjc ships the package")
    both = set(files["tjc-tools"]) & set(files["python3-tjc"])
    check(not both, f"no file in both packages ({sorted(both)[:3]})")

    root = os.path.join(work, "root")
    for deb in debs.values():
        run("dpkg-deb", "-x", deb, root)
    elves = [os.path.join(root, "usr/bin", b) for b in os.listdir(os.path.join(root, "usr/bin"))]
    elves += [os.path.join(root, p.lstrip("/")) for p in files["python3-tjc"] if p.endswith(".so")]
    for e in elves:
        desc = run("file", "-b", e)
        check("ELF" in desc and "not stripped" not in desc, f"{os.path.basename(e)} stripped")

    # Each dependency from Debian 12's archive (apt-cache madison lists repositories only, not
    # what happens to be installed here): what a fresh machine's apt would download.
    for f in (tools, python):
        for dep in {d.split()[0] for d in f["Depends"].split(",")}:
            archive = run("apt-cache", "madison", dep)
            check(" bookworm" in archive, f"{f['Package']}: {dep} is in Debian 12's archive")

    sim = run("apt-get", "install", "--simulate", "--no-install-recommends", debs["tjc-tools"],
              debs["python3-tjc"])
    for name in debs:
        check(f"Inst {name} " in sim, f"apt-get install --simulate would install {name}")

    # The unpacked tree as an installed one: its tools and package, not the build's.
    run(os.path.join(root, "usr/bin/jointctl"), "--help")
    png = os.path.join(work, "sil.png")
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    run(os.path.join(root, "usr/bin/joint_sil"), "--scenario", "torque-step", "--duration", "0.2",
        "--quiet", "--plot", png, env=env)
    with open(png, "rb") as f:
        check(f.read(8) == b"\x89PNG\r\n\x1a\n", "the unpacked joint_sil --plot wrote a PNG")
    env["PYTHONPATH"] = os.path.join(root, "usr/lib/python3/dist-packages")
    out = run("/usr/bin/python3", "-c", "import tjc; print(tjc.__file__)", env=env)
    check(out.startswith(root), f"import tjc from the unpacked python3-tjc ({out.strip()})")
    shutil.rmtree(work)
    return 0


if __name__ == "__main__":
    sys.exit(main())
