#!/usr/bin/env bash
# Static analysis of the firmware subset: cppcheck and clang-tidy on every translation unit under
# firmware/ and hal/ in a build's compile_commands.json (so each sees the flags and include paths
# it is built with, generated headers included; headers come along through the units that include
# them). Fails on any finding. docs/SAFETY.md says which checks and why.
#
#   scripts/lint.sh BUILD_DIR [cppcheck|clang-tidy|all]     (BUILD_DIR configured and built)
#
# cppcheck: warning, performance and portability checks, C++20, suppressions only from
# tests/lint/cppcheck_suppressions.txt (each with its reason) or inline ones in the code.
# clang-tidy: the repository's .clang-tidy, every enabled check an error.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:?usage: scripts/lint.sh BUILD_DIR [cppcheck|clang-tidy|all]}"
what="${2:-all}"
build="$(cd "$build" && pwd)"
db="$build/compile_commands.json"
jobs="${TJC_LINT_JOBS:-2}"
[[ -f "$db" ]] || { echo "lint: no $db (configure the build first)" >&2; exit 2; }

# The firmware and HAL units of this build, one per line.
mapfile -t units < <(python3 - "$db" "$root" <<'PY'
import json, os, sys
db, root = sys.argv[1], sys.argv[2]
seen = set()
for e in json.load(open(db)):
    f = os.path.normpath(os.path.join(e["directory"], e["file"]))
    rel = os.path.relpath(f, root)
    if rel.split(os.sep)[0] in ("firmware", "hal") and f not in seen:
        seen.add(f)
        print(f)
PY
)
if [[ ${#units[@]} -eq 0 ]]; then
  echo "lint: no firmware/ or hal/ units in $db" >&2
  exit 2
fi
echo "lint: ${#units[@]} units under firmware/ and hal/"
status=0

run_cppcheck() {
  command -v cppcheck >/dev/null || { echo "lint: cppcheck not installed" >&2; return 2; }
  local filters=()
  for u in "${units[@]}"; do filters+=("--file-filter=$u"); done
  local cache="$build/cppcheck-build"
  mkdir -p "$cache"
  echo "lint: $(cppcheck --version)"
  # From the build directory: cppcheck 2.10 matches --file-filter there (and exits 0 when nothing
  # matches, hence the check of its output).
  local out rc=0
  out="$(cd "$build" && cppcheck --project=compile_commands.json "${filters[@]}" \
    --std=c++20 --enable=warning,performance,portability \
    --inline-suppr --suppressions-list="$root/tests/lint/cppcheck_suppressions.txt" \
    --suppress=missingIncludeSystem --cppcheck-build-dir="$cache" \
    -j "$jobs" --quiet --error-exitcode=1 \
    --template='{file}:{line}: {severity} [{id}] {message}' 2>&1)" || rc=$?
  [[ -z "$out" ]] || printf '%s\n' "$out"
  if grep -q '^cppcheck: error' <<<"$out"; then rc=2; fi
  return $rc
}

run_clang_tidy() {
  local tidy
  tidy="$(command -v clang-tidy || true)"
  [[ -n "$tidy" ]] || { echo "lint: clang-tidy not installed" >&2; return 2; }
  [[ -f "$root/.clang-tidy" ]] || { echo "lint: no .clang-tidy at $root" >&2; return 2; }
  echo "lint: $("$tidy" --version | grep -i version | head -1)"
  # One clang-tidy per unit, $jobs at a time; every enabled check is an error.
  local log rc=0
  log="$(mktemp)"
  printf '%s\n' "${units[@]}" |
    xargs -P "$jobs" -I{} "$tidy" -p "$build" --quiet --warnings-as-errors='*' {} >"$log" 2>&1 ||
    rc=1
  grep -v -E '^[0-9]+ warnings?( and [0-9]+ errors?)? generated\.$|^Suppressed [0-9]+ warnings|^Use -header-filter|^Use -system-headers' \
    "$log" || true
  rm -f "$log"
  return $rc
}

if [[ "$what" == cppcheck || "$what" == all ]]; then
  run_cppcheck || status=1
fi
if [[ "$what" == clang-tidy || "$what" == all ]]; then
  run_clang_tidy || status=1
fi
[[ $status -eq 0 ]] && echo "lint: clean"
exit $status
