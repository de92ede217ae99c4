#!/usr/bin/env bash
# Mutation testing with cargo-mutants (configuration: .cargo/mutants.toml; figures and method:
# docs/testing.md). Installs the pinned cargo-mutants (tests/cargo-tools.txt) when it is missing.
#
#   tests/mutants.sh [PATH...] [-- ARGS]   mutants of PATH (files or directories under src/; all
#                                          of src/ by default), extra ARGS for cargo mutants,
#                                          e.g. -- --shard 0/14 --sharding round-robin
#   tests/mutants.sh --in-diff [BASE]      only the mutants in the lines of src/ this branch
#                                          changes against its merge base with BASE (default:
#                                          main, else origin/main; on the base itself: the last
#                                          commit), at most MUTANTS_MAX (40) of them: what CI runs
#
# It mutates the working tree in place (cargo-mutants puts every file back, also on Ctrl-C),
# so do not edit the sources while it runs. Results: target/mutants/mutants.out/ (MUTANTS_OUT
# for another folder). A missed mutant fails the run unless tests/mutants-equivalent.txt lists
# it (without its line:column) with the reason it cannot be caught. A mutant whose tests time
# out counts as caught (docs/testing.md): the suite does not pass under it; the timed-out
# mutants are printed.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

# The pinned cargo-mutants (tests/cargo-tools.txt), installed when missing.
tests/cargo_tools.sh cargo-mutants

out="${MUTANTS_OUT:-target/mutants}"
mkdir -p "$out"
# The random call-sequence test is kept, with fewer sequences per mutant.
export CALL_SEQUENCE_CASES="${CALL_SEQUENCE_CASES:-40}"
run=(nice -n 15 cargo mutants --in-place --output "$out")

files=()
extra=()
if [ "${1:-}" = "--in-diff" ]; then
  base_ref="${2:-}"
  if [ -z "$base_ref" ]; then
    for r in main origin/main; do
      if git rev-parse --verify -q "$r" >/dev/null; then base_ref=$r; break; fi
    done
  fi
  base=""
  if [ -n "$base_ref" ]; then base="$(git merge-base HEAD "$base_ref" 2>/dev/null || true)"; fi
  if [ -z "$base" ] || [ "$base" = "$(git rev-parse HEAD)" ]; then
    base="$(git rev-parse -q --verify HEAD~1 || true)"
  fi
  if [ -z "$base" ]; then
    echo "mutants: no base commit to compare with (a single-commit clone): nothing to mutate"
    exit 0
  fi
  git diff "$base" HEAD -- src/ >"$out/change.diff"
  if [ ! -s "$out/change.diff" ]; then
    echo "mutants: no change in src/ since $(git rev-parse --short "$base"): nothing to mutate"
    exit 0
  fi
  n="$(cargo mutants --list --in-diff "$out/change.diff" | wc -l)"
  if [ "$n" -eq 0 ]; then
    echo "mutants: the change since $(git rev-parse --short "$base") creates no mutants"
    exit 0
  fi
  max="${MUTANTS_MAX:-40}"
  extra=(--in-diff "$out/change.diff")
  if [ "$n" -gt "$max" ]; then
    shards=$(((n + max - 1) / max))
    echo "mutants: $n mutants in the change; testing every ${shards}th (--shard 0/$shards)"
    extra+=(--shard "0/$shards" --sharding round-robin)
  else
    echo "mutants: $n mutants in the change since $(git rev-parse --short "$base")"
  fi
else
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do
    if [ -d "$1" ]; then files+=(-f "${1%/}/**/*.rs"); else files+=(-f "$1"); fi
    shift
  done
  if [ "${1:-}" = "--" ]; then shift; extra=("$@"); fi
fi

status=0
"${run[@]}" ${files[@]+"${files[@]}"} ${extra[@]+"${extra[@]}"} || status=$?
# Exit 3: some mutants timed out (cargo-mutants says so before it says missed, so missed ones
# may be there too): they count as caught, and the missed ones are judged below.
if [ "$status" -eq 3 ]; then
  echo "mutants: timed out, counted as caught:"
  if [ -f "$out/mutants.out/timeout.txt" ]; then sed 's/^/  /' "$out/mutants.out/timeout.txt"; fi
  status=0
  if [ -s "$out/mutants.out/missed.txt" ]; then status=2; fi
fi
# Exit 2: some mutants were missed; those listed as equivalent are accepted.
if [ "$status" -eq 2 ]; then
  unlisted="$(sed -E 's/^([^:]+):[0-9]+:[0-9]+: /\1: /' "$out/mutants.out/missed.txt" \
    | grep -vxF -f <(grep -v '^#' tests/mutants-equivalent.txt | sed -E 's/ +# .*$//' | grep -v '^$') || true)"
  if [ -z "$unlisted" ]; then
    echo "mutants: every missed mutant is listed in tests/mutants-equivalent.txt"
    status=0
  else
    echo "mutants: missed, and not listed as equivalent in tests/mutants-equivalent.txt:"
    echo "$unlisted"
  fi
fi
exit "$status"
