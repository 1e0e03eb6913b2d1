#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: installs what is missing, configures, builds
# and runs every test (unit, scenario, cross build of the firmware) through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
cmake --workflow --preset host
