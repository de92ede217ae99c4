#!/usr/bin/env bash
# Instructions per step of DEActuator.fmu through its C ABI, counted by callgrind (valgrind):
# a count that does not depend on the machine's load (docs/performance.md, "Instructions per
# step"). The loop is tests/instructions/step_loop.c, built with gcc; callgrind collects only
# inside the FMI calls of a step (--toggle-collect), so the loop's own work is not counted.
#
#   tests/instructions/count.sh             the per-step counts of every case (about 15 s)
#   tests/instructions/count.sh --check     the default run only, against the budget (about
#                                           3 s after the FMU is built): what CI runs
#   tests/instructions/count.sh --profile   the cases, then the default run's profile by
#                                           function (the profiling build, with symbols)
#   tests/instructions/count.sh --worst     the most instructions any single step takes, per
#                                           case (one callgrind dump per step; about 1 min)
#   --fmu PATH                              count that FMU (else `cargo fmu` packages one)
#
# The cases (step_loop.c): per step one fmi2DoStep of 1 ms and one fmi2GetReal of 4 outputs
# (position mode: plus one fmi2SetReal of 2 inputs); Model Exchange: fmi2SetTime +
# fmi2SetContinuousStates + fmi2GetDerivatives per right-hand side.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
# The default step's budget in instructions: the count of the code (2,024 with the finite
# checks of docs/fuzzing.md finding 11; 1,988 before them) plus about 3 %, so that a gain
# cannot silently be lost (the target is 2,000: docs/performance.md says what it would take).
budget="${INSTRUCTION_BUDGET:-2090}"
target=2000
mode=all
fmu=""
while [ $# -gt 0 ]; do
  case "$1" in
    --check) mode=check ;;
    --profile) mode=profile ;;
    --worst) mode=worst ;;
    --fmu) shift; fmu="${1:?--fmu needs a path}" ;;
    *) echo "count.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
command -v valgrind >/dev/null || { echo "count.sh: valgrind is needed (Debian: valgrind)" >&2; exit 1; }
command -v gcc >/dev/null || { echo "count.sh: gcc is needed" >&2; exit 1; }
[ -f /usr/include/valgrind/callgrind.h ] || { echo "count.sh: valgrind/callgrind.h is needed (Debian: valgrind)" >&2; exit 1; }
out="$root/target/instructions"
mkdir -p "$out"
if [ -z "$fmu" ]; then
  build=(cargo fmu --platform linux64)
  fmu=target/fmu/DEActuator.fmu
  if [ "$mode" = profile ]; then
    build=(cargo fmu --profiling)
    fmu=target/fmu-profiling/DEActuator.fmu
  fi
  "${build[@]}" >/dev/null 2>"$out/cargo-fmu.log" || { cat "$out/cargo-fmu.log" >&2; exit 1; }
fi
rm -rf "$out/unpacked"
python3 -c 'import sys, zipfile; zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])' "$fmu" "$out/unpacked"
gcc -std=c11 -Wall -Wextra -Werror -O2 tests/instructions/step_loop.c -o "$out/step_loop" -ldl -lm

# count CASE STEPS OUTFILE [EXTRA VALGRIND OPTIONS]: total instructions inside the case's FMI
# calls; prints nothing, leaves the callgrind file.
count() {
  local case=$1 steps=$2 file=$3
  shift 3
  local toggles=(--toggle-collect=fmi2DoStep --toggle-collect=fmi2GetReal)
  case "$case" in
    position) toggles+=(--toggle-collect=fmi2SetReal) ;;
    me) toggles=(--toggle-collect=fmi2SetTime --toggle-collect=fmi2SetContinuousStates --toggle-collect=fmi2GetDerivatives) ;;
  esac
  valgrind --tool=callgrind --collect-atstart=no "${toggles[@]}" --callgrind-out-file="$file" "$@" \
    "$out/step_loop" "$out/unpacked" "$case" "$steps" >"$out/$case.steps" 2>"$out/$case.log" \
    || { cat "$out/$case.log" >&2; echo "count.sh: the $case loop failed" >&2; exit 1; }
}

# per_step CASE STEPS: instructions per step of CASE over STEPS steps.
per_step() {
  local case=$1 steps=$2 file="$out/callgrind.$1"
  count "$case" "$steps" "$file"
  local done total
  done="$(tail -n 1 "$out/$case.steps")"
  total="$(awk '/^totals:/ {print $2}' "$file")"
  awk -v t="$total" -v n="$done" 'BEGIN { printf "%.0f", t / n }'
}

describe() {
  case "$1" in
    default) echo "default run (profile, controller, noise): DoStep(1 ms) + GetReal(4)" ;;
    open) echo "profile open loop: DoStep(1 ms) + GetReal(4)" ;;
    force) echo "force mode, open loop: DoStep(1 ms) + GetReal(4)" ;;
    position) echo "position mode, controller: SetReal(2) + DoStep(1 ms) + GetReal(4)" ;;
    me) echo "Model Exchange RHS (force mode): SetTime + SetContinuousStates + GetDerivatives" ;;
    saturation) echo "default run, reference.amplitude = 4 N (both commands saturate)" ;;
    split) echo "default run, sensor.Ts = 0.5 ms (a sample between two ticks)" ;;
    offgrid) echo "default run in 0.7 ms steps (substeps off the 1 ms grid)" ;;
    stroke) echo "motion.amplitude = 25 mm: stops at the frame (bisection) at t = 0.2952 s" ;;
  esac
}

case "$mode" in
  check)
    n="$(per_step default 12000)"
    echo "instructions per step, default run (12 s at 1 ms, DoStep + GetReal(4)): $n (budget $budget; target $target)"
    if [ "$n" -gt "$budget" ]; then
      echo "count.sh: the default step takes $n instructions, above its budget of $budget" >&2
      exit 1
    fi
    ;;
  all | profile)
    printf '%-88s %s\n' "case (12 s at 1 ms; ME: 12000 evaluations)" "instructions per step"
    for c in default open force position me; do
      printf '%-88s %s\n' "$(describe "$c")" "$(per_step "$c" 12000)"
    done
    if [ "$mode" = profile ]; then
      echo
      echo "default run, by function (inclusive and self instructions per step):"
      python3 tests/instructions/profile.py "$out/callgrind.default" 12000 40
    fi
    ;;
  worst)
    # One callgrind dump per step (STEP_LOOP_DUMP=1): the largest is the worst step.
    printf '%-88s %8s %8s %s\n' "case" "mean" "max" "at step"
    for c in default open force position saturation split offgrid stroke; do
      dir="$out/dumps.$c"
      rm -rf "$dir" && mkdir -p "$dir"
      steps=12000
      STEP_LOOP_DUMP=1 count "$c" "$steps" "$dir/cg" --dump-instr=no
      python3 - "$dir" "$c" "$(describe "$c")" <<'EOF'
import glob, re, sys
d, case, what = sys.argv[1], sys.argv[2], sys.argv[3]
per = []
for f in glob.glob(d + "/cg.*"):
    m = re.search(r"\.(\d+)$", f)
    if not m:
        continue
    with open(f) as fh:
        for line in fh:
            if line.startswith("totals:"):
                per.append((int(line.split()[1]), int(m.group(1))))
                break
per.sort()
# Dump k (k = 1, 2, ...) follows step k - 1 (the steps count from 0).
steps = [(n, k - 1) for n, k in per]
mean = sum(n for n, _ in steps) / len(steps)
n, k = steps[-1]
print(f"{what:<88} {mean:8.0f} {n:8d} {k}")
EOF
      rm -rf "$dir"
    done
    ;;
esac
