#!/usr/bin/env bash
# Installs, with apt-get, exactly the Debian packages the build, the tests and the demo need
# that are not yet installed. Idempotent; prints nothing when everything is present.
set -euo pipefail

packages=(
  cmake ninja-build g++ clang libclang-rt-14-dev clang-tidy clang-format  # host, sanitizers, fuzzing
  python3                                                  # protocol generator (tomllib)
  libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev  # libraries
  libcli11-dev libtomlplusplus-dev                         # host tools: CLI and config
  libcpp-httplib-dev libjs-chart.js                        # jointctl dashboard: HTTP/SSE, plots
  chromium chromium-driver python3-selenium                # the dashboard's browser test
  python3-matplotlib python3-numpy                         # plots (Debian's /usr/bin/python3)
  pybind11-dev python3-pybind11 python3-dev python3-pytest  # the tjc Python package and its tests
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib  # MCU cross build
  qemu-system-arm                                          # the firmware image under QEMU
  qemu-system-x86 qemu-system-data busybox-static          # the SocketCAN VM (kernel: tests/vm)
  libsocketcan-dev can-utils python3-can                   # SocketCAN driver, interop peers
  cppcheck                                                 # static analysis
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

echo "bootstrap: installing ${missing[*]}"
sudo=""
[[ $(id -u) -eq 0 ]] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "bootstrap: done"
