#!/usr/bin/env bash
# Clean builds of the same commit give byte-identical FMUs and SSP (every file `cargo fmu`
# writes into target/fmu/: DEActuator.fmu, DEActuator-fmi3.fmu, DEController.fmu,
# DEActuatorBench.ssp). The commit (HEAD) is cloned to a path of its own and built there with
# `cargo fmu` in an empty target folder; its files must equal the reference build's. Every
# FMU carries every platform's library (linux64, win64, darwin64 and the FMI 3.0 folders), so
# each of them is compared; and no library of the clean build may name the clone's path.
#
#   tests/reproducible_build.sh REF_DIR   one clean build, compared with the files in REF_DIR,
#                                         which a build of the same commit in another place
#                                         wrote (.ci/run: the suite's own build, which
#                                         tests/run_all.sh keeps in target/ci-run/fmu-built/)
#   tests/reproducible_build.sh           two clean builds, in two clones at different paths
#
# The pinned build tools (target/tools/) are shared, so they are downloaded once.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ref="${1:-}"
work="$root/target/repro"
rm -rf "$work"
mkdir -p "$work"
export CARGO_FMU_TOOLS_DIR="${CARGO_FMU_TOOLS_DIR:-$root/target/tools}"
unset CARGO_TARGET_DIR

build() { # clone name -> the folder of its FMUs (run in $(...), where set -e is off: each step checked)
  git clone --quiet --no-hardlinks "$root" "$work/$1" \
    || { echo "reproducible_build.sh: git clone into $work/$1 failed" >&2; return 1; }
  (cd "$work/$1" && nice -n 10 cargo fmu >/dev/null) \
    || { echo "reproducible_build.sh: cargo fmu failed in the clean clone $work/$1" >&2; return 1; }
  echo "$work/$1/target/fmu"
}

if [ -n "$ref" ]; then
  ref="$(cd "$ref" && pwd)"
  [ -f "$ref/DEActuator.fmu" ] || { echo "reproducible_build.sh: no DEActuator.fmu in $ref" >&2; exit 2; }
  if [ -n "$(git -C "$root" status --porcelain --untracked-files=no)" ]; then
    echo "reproducible_build.sh: the work tree has uncommitted changes, so $ref may not be HEAD's build" >&2
    exit 2
  fi
  a="$ref"
  b="$(build build-b)"
else
  a="$(build a)"
  b="$(build build-b)"
fi

status=0
n=0
for f in "$b"/*; do
  name="$(basename "$f")"
  n=$((n + 1))
  if cmp -s "$a/$name" "$f"; then
    echo "reproducible: $name, $(wc -c <"$f") bytes ($(sha256sum "$f" | cut -c1-16)), the same in both builds"
  else
    status=1
    echo "NOT reproducible: $name differs between $a and $b" >&2
    (cd "$work" && rm -rf ua ub && mkdir ua ub && (cd ua && unzip -q "$a/$name") && (cd ub && unzip -q "$f") \
      && diff -r ua ub) >&2 || true
  fi
done
# Every platform's library is in the second build's FMUs (a route that wrote nothing would
# otherwise compare equal to a reference that lacks it too).
declare -A want=(
  [DEActuator.fmu]="binaries/linux64/DEActuator.so binaries/win64/DEActuator.dll binaries/darwin64/DEActuator.dylib"
  [DEController.fmu]="binaries/linux64/DEController.so binaries/win64/DEController.dll binaries/darwin64/DEController.dylib"
  [DEActuator-fmi3.fmu]="binaries/x86_64-linux/DEActuator.so binaries/x86_64-windows/DEActuator.dll binaries/aarch64-darwin/DEActuator.dylib binaries/x86_64-darwin/DEActuator.dylib"
)
for name in "${!want[@]}"; do
  # The listing into a variable first: `unzip -l | grep -q` would stop reading early, and
  # unzip's SIGPIPE would fail the pipeline under pipefail.
  members="$(unzip -Z1 "$b/$name" 2>/dev/null || true)"
  for m in ${want[$name]}; do
    if ! grep -qxF "$m" <<<"$members"; then
      status=1
      echo "NOT complete: $name has no $m" >&2
    fi
  done
done
# The paths of the build machine: the clone's folder (under $root), this checkout, the shared
# tools folder (zig and its caches) and the home folder (cargo's registry); an empty or `/`
# one would match every file, so it is left out.
paths=()
shown=()
for p in "$work/build-b" "$root" "$CARGO_FMU_TOOLS_DIR" "${HOME:-}"; do
  if [ -n "$p" ] && [ "$p" != / ]; then paths+=(-e "$p") && shown+=("$p"); fi
done
for f in "$b"/*.fmu; do
  # The libraries of every platform folder: no path of the build machine in them.
  for lib in $(unzip -Z1 "$f" | grep '^binaries/.*[^/]$'); do
    # grep -c reads all its input (grep -q would stop early, and unzip's SIGPIPE would fail the
    # pipeline under pipefail).
    hits="$(unzip -p "$f" "$lib" | grep -caF "${paths[@]}" || true)"
    if [ "${hits:-0}" != 0 ]; then
      status=1
      echo "NOT reproducible: $(basename "$f"):$lib names a path of the build machine (one of ${shown[*]})" >&2
    fi
  done
done
[ "$n" -ge 4 ] || { echo "reproducible_build.sh: the clean build wrote only $n files into $b" >&2; exit 1; }
[ "$status" = 0 ] && rm -rf "$work"
exit "$status"
