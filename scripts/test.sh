#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: installs what is missing, configures, builds
# and runs every test through ctest: short fuzzing runs over the committed corpora (clang,
# libFuzzer), then the unit, SIL scenario and protocol tests and the MCU cross build.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
cmake --workflow --preset fuzz
cmake --workflow --preset host
