#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: installs what is missing, configures, builds
# and runs every test through ctest: short fuzzing runs over the committed corpora (clang,
# libFuzzer), the whole suite under ASan + UBSan (clang), then the whole suite in the host build
# (unit, SIL scenario and protocol tests, the MCU cross build).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
cmake --workflow --preset fuzz
cmake --workflow --preset host-asan
cmake --workflow --preset host
