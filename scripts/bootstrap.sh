#!/usr/bin/env bash
# Installs, with apt-get, exactly the Debian packages the build, the tests and the demo need
# that are not yet installed. Idempotent; prints nothing when everything is present.
#   scripts/bootstrap.sh           the build, the tests and the demo
#   scripts/bootstrap.sh --bench   also the flash tools for a real board (openocd, st-flash)
set -euo pipefail

bench=0
for arg in "$@"; do
  case "$arg" in
    --bench) bench=1 ;;
    -h|--help) sed -n '2,5p' "$0"; exit 0 ;;
    *) echo "bootstrap: unknown option '$arg' (--bench)" >&2; exit 2 ;;
  esac
done

packages=(
  cmake ninja-build g++ clang libclang-rt-14-dev clang-tidy clang-format  # host, sanitizers, fuzzing
  python3                                                  # protocol generator (tomllib)
  libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev  # libraries
  libcli11-dev libtomlplusplus-dev                         # host tools: CLI and config
  libcpp-httplib-dev                                       # jointctl dashboard: HTTP/SSE
  chromium chromium-driver python3-selenium                # the dashboard's browser test
  python3-matplotlib python3-numpy                         # plots (Debian's /usr/bin/python3)
  pybind11-dev python3-pybind11 python3-dev python3-pytest  # the tjc Python package and its tests
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib  # MCU cross build
  qemu-system-arm                                          # the firmware image under QEMU
  qemu-system-x86 qemu-system-data busybox-static          # the SocketCAN VM (kernel: tests/vm)
  libsocketcan-dev can-utils python3-can                   # SocketCAN driver, interop peers
  python3-canmatrix                                        # canconvert of the shipped DBCs (test)
  cppcheck                                                 # static analysis
  debootstrap                                              # the packages on a fresh Debian 12 (test)
)
# The flash target (firmware/targets/stm32f405: `flash`) uses whichever it finds when it runs.
[[ $bench -eq 1 ]] && packages+=(openocd stlink-tools)

# npm for the dashboard's uPlot (below); a Node.js that brings its own npm counts.
command -v npm >/dev/null || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "bootstrap: installing ${missing[*]}"
  sudo=""
  [[ $(id -u) -eq 0 ]] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  echo "bootstrap: done"
fi

# The dashboard page's charting library, uPlot, exactly as tools/dashboard/package-lock.json
# pins it (the build copies it next to the page; nothing of it is committed).
dash="$(cd "$(dirname "$0")/.." && pwd)/tools/dashboard"
if [[ ! -f "$dash/node_modules/.package-lock.json" ||
      "$dash/package-lock.json" -nt "$dash/node_modules/.package-lock.json" ]]; then
  echo "bootstrap: npm ci in tools/dashboard (uPlot)"
  npm ci --prefix "$dash" --no-audit --no-fund --silent
fi
