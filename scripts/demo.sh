#!/usr/bin/env bash
# The paper's experiment in the SIL: both controllers (PI + DOB, PI + friction compensator) on the
# simulated joint, with the Table 2 gains; writes out/paper.png (Fig. 5/6 style) and
# out/paper.json, and prints the metrics table. Then the tuned gain set on a position step.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
cmake --preset host >/dev/null
cmake --build --preset host --target joint_sil
mkdir -p out
sil=build/host/tools/joint_sil/joint_sil
"$sil" --scenario paper --controller both --plot out/paper.png --summary-json out/paper.json \
  --csv out/paper.csv
"$sil" --config tools/joint_sil/configs/tuned.toml --scenario position-step --controller both \
  --plot out/position-step-tuned.png --summary-json out/position-step-tuned.json
echo "demo: out/paper.png, out/paper.json, out/position-step-tuned.png"
