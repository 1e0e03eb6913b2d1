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
#
# A cross build (its compiler arm-none-eabi-*: the stm32f405 preset) lints the units under
# firmware/targets/, the only code that is never built for the host; hal/stm32f4 (header-only)
# comes along through them. The rest of firmware/ is the same source as in the host build, which
# lints it. clang-tidy gets the target (--target=arm-none-eabi) and the cross compiler's own
# libstdc++/newlib include directories for the core's multilib; cppcheck the ARM platform
# (32-bit long and pointers, unsigned char).
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:?usage: scripts/lint.sh BUILD_DIR [cppcheck|clang-tidy|all]}"
what="${2:-all}"
build="$(cd "$build" && pwd)"
db="$build/compile_commands.json"
jobs="${TJC_LINT_JOBS:-2}"
[[ -f "$db" ]] || { echo "lint: no $db (configure the build first)" >&2; exit 2; }

# The compiler of the build and, for a cross build, the flags that select its multilib.
mapfile -t compiler < <(python3 - "$db" <<'PY'
import json, shlex, sys
e = json.load(open(sys.argv[1]))[0]
args = e["arguments"] if "arguments" in e else shlex.split(e["command"])
print(args[0])
for a in args[1:]:
    if a.startswith(("-mcpu=", "-mfpu=", "-mfloat-abi=", "-march=")) or a in ("-mthumb", "-marm"):
        print(a)
PY
)
cross=0
[[ "$(basename "${compiler[0]}")" == arm-none-eabi-* ]] && cross=1
if [[ $cross -eq 1 ]]; then
  scope=(firmware/targets)
else
  scope=(firmware hal)
fi

# The units of this build in scope, one per line.
mapfile -t units < <(python3 - "$db" "$root" "${scope[@]}" <<'PY'
import json, os, sys
db, root, scope = sys.argv[1], sys.argv[2], sys.argv[3:]
seen = set()
for e in json.load(open(db)):
    f = os.path.normpath(os.path.join(e["directory"], e["file"]))
    rel = os.path.relpath(f, root)
    if any(rel == s or rel.startswith(s + os.sep) for s in scope) and f not in seen:
        seen.add(f)
        print(f)
PY
)
if [[ ${#units[@]} -eq 0 ]]; then
  echo "lint: no units under ${scope[*]} in $db" >&2
  exit 2
fi
if [[ $cross -eq 1 ]]; then
  echo "lint: ${#units[@]} units under ${scope[*]} (cross build: ${compiler[*]})"
else
  echo "lint: ${#units[@]} units under ${scope[*]}"
fi

# clang-tidy's view of a cross unit: a copy of the build's database ($build/lint-clang) in which
# clang parses each unit for the same target, with the cross compiler's C++ and C library headers
# (gcc's own include/ and include-fixed/ hold its builtin headers, which clang brings itself) and
# without the GCC-only options (firmware/targets/stm32f405: -fno-if-conversion, ...; GCC-only
# warning flags such as -Wno-psabi are ignored). Findings are reported for firmware/targets and
# hal/ (docs/SAFETY.md says why not the rest of firmware/ here).
# bugprone-dynamic-static-initializers only runs with -fno-threadsafe-statics (so only here), and
# clang-tidy 14 flags every header variable whose initializer it cannot evaluate: every static
# constexpr member of a class template (value-dependent in the pattern: bxcan's kMaxFilters,
# Joint::kRunTorque) and every extern declaration (image.hpp's g_joint). Those were all it found
# on the images; the startup code runs the images' few dynamic initialisers before main.
tidy_db="$build"
tidy_args=()
if [[ $cross -eq 1 ]]; then
  tidy_db="$build/lint-clang"
  tidy_args=(--checks=-bugprone-dynamic-static-initializers '--header-filter=(firmware/targets|hal)/.*')
  mapfile -t sys_includes < <(echo | "${compiler[0]}" "${compiler[@]:1}" -std=c++20 -xc++ -E -v - 2>&1 |
    sed -n '/^#include <...> search starts here:/,/^End of search list/{s/^ //p}')
  [[ ${#sys_includes[@]} -gt 0 ]] ||
    { echo "lint: no include directories from ${compiler[0]} -v" >&2; exit 2; }
  mkdir -p "$tidy_db"
  python3 - "$db" "$tidy_db/compile_commands.json" "${sys_includes[@]}" <<'PY'
import json, os, shlex, sys
src, dst, includes = sys.argv[1], sys.argv[2], sys.argv[3:]
gcc_only = {"-fno-if-conversion", "-fno-if-conversion2", "-fno-reorder-blocks"}
extra = ["-Wno-unknown-warning-option"]
for d in includes:
    d = os.path.realpath(d)
    if os.path.basename(d) in ("include", "include-fixed") and "/gcc/arm-none-eabi/" in d:
        continue  # gcc's builtin headers (stddef.h, arm_acle.h, ...): clang has its own
    extra.append("-isystem" + d)
out = []
for e in json.load(open(src)):
    args = e["arguments"] if "arguments" in e else shlex.split(e["command"])
    args = [args[0], "--target=arm-none-eabi"] + [a for a in args[1:] if a not in gcc_only] + extra
    out.append({"directory": e["directory"], "file": e["file"], "arguments": args})
with open(dst, "w") as f:
    json.dump(out, f, indent=1)
PY
fi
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
  local platform=()
  [[ $cross -eq 1 ]] && platform=(--platform=arm32-wchar_t4)
  out="$(cd "$build" && cppcheck --project=compile_commands.json "${filters[@]}" "${platform[@]}" \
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
    xargs -P "$jobs" -I{} "$tidy" -p "$tidy_db" --quiet --warnings-as-errors='*' \
      "${tidy_args[@]}" {} >"$log" 2>&1 ||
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
