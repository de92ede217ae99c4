#!/usr/bin/env bash
# The whole test suite: formatting, lints, Rust unit and C-ABI tests, then the Python suite
# (fmpy and scipy) in the repo's venv, valgrind, the strict C masters, the fuzz targets and the
# mutation tests of the change (docs/testing.md, docs/fuzzing.md, docs/c-master.md). Installs
# what it needs. This is the README's test command, and .ci/run runs it.
#
# Every `== phase` prints its wall and CPU time when it ends, and target/ci-run/times.tsv keeps
# them (tests/ci_lib.sh). To fit a fresh 2-core machine, what waits on the network or uses one
# core runs beside the builds: the Debian packages, the Python venv and the pinned cargo tools
# are installed in the background from the start (the tools at a lower priority, so that they
# take the cycles the builds leave), and valgrind's memcheck runs beside pytest. Each crate
# compiles once per profile: `cargo test`, the memcheck workload and the mutation tests share
# the `ci` profile.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source tests/ci_lib.sh

system_packages() {
  # The win64 route of `cargo fmu` (build/launcher/src/windows.rs: Debian's Rust with its std
  # source, MinGW-w64) and the wine root's mmdebstrap (tests/windows/wine_root.sh).
  ci_apt_install --no-install-recommends rustc-web cargo-web rust-web-src gcc-mingw-w64-x86-64 mmdebstrap
  # chromium: tests/python/test_fmu_documentation.py renders the FMU's documentation page;
  # libtbb12: Ecos (ecospy); valgrind: the memcheck phases; g++: libFuzzer.
  ci_apt_install chromium libtbb12 valgrind g++
  echo "chromium $(chromium --version 2>/dev/null | awk '{print $2}'), $(valgrind --version), $(/usr/bin/rustc --version), $(x86_64-w64-mingw32-gcc --version | head -n 1)"
}
python_venv() {
  # libtbb12 comes with the Debian packages phase: one apt at a time.
  SETUP_VENV_NO_APT=1 tests/setup_venv.sh | tail -n 1 >"$CI_DIR/python"
  "$(cat "$CI_DIR/python")" -c 'import sys; print("venv:", sys.executable, sys.version.split()[0])'
}
packages="chromium (tests/python/test_fmu_documentation.py renders the FMU's documentation page) and the other Debian packages: libtbb12, valgrind, g++, the win64 route's"
bg_phase --no-kill "$packages" system_packages
bg_phase "Python venv" python_venv
# The main job's own venv, which tests/python/test_docs.py runs the main job and the quick start
# in (examples/setup_venv.sh makes it once; the test's call then finds it made).
bg_phase "examples venv (.venv-examples: examples/setup_venv.sh)" examples/setup_venv.sh
bg_phase "cargo tools: cargo-deny, cargo-fuzz, cargo-mutants (tests/cargo_tools.sh)" nice -n 10 tests/cargo_tools.sh

phase "cargo fmt --check" cargo fmt --all -- --check
phase "cargo clippy" cargo clippy --workspace --all-targets --quiet -- -D warnings
phase "cargo doc (rustdoc warnings are errors: broken links, ambiguous names)" env RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
phase "cargo test" cargo test --workspace --profile ci --quiet

wait_phase "$packages"
# The wine root (about 1 GB from Debian's trixie) downloads while the FMUs build.
bg_phase "wine root (tests/windows/wine_root.sh: Debian trixie with wine 10)" tests/windows/wine_root.sh

build_for_pytest() {
  # What tests/python/conftest.py builds at the start of pytest, built here so that pytest
  # and valgrind below each have a core to themselves: the FMUs (linux64, win64, darwin64) and the
  # sweep's native driver.
  cargo fmu --cross-check >/dev/null
  # Kept for the reproducibility check of .ci/run (tests/reproducible_build.sh).
  rm -rf "$CI_DIR/fmu-built" && cp -r target/fmu "$CI_DIR/fmu-built"
  cargo build --release --quiet -p de-actuator-driver
  # The memcheck workload, in the profile of `cargo test` above (already built there).
  cargo test --profile ci --quiet --test memcheck --no-run --message-format=json 2>/dev/null \
    | python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("executable") and m.get("target", {}).get("name") == "memcheck":
        print(m["executable"])' >"$CI_DIR/memcheck-bin"
  test -x "$(cat "$CI_DIR/memcheck-bin")"
}
phase "build: the FMUs, linux64, win64 and darwin64 (cargo fmu --cross-check), the sweep's driver, the memcheck workload" build_for_pytest

wait_phase "Python venv"
py="$(cat "$CI_DIR/python")"
phase "pyflakes" "$py" -m pyflakes tests/python tests/windows examples
wait_phase "examples venv (.venv-examples: examples/setup_venv.sh)"

memcheck() {
  valgrind --quiet --error-exitcode=1 --leak-check=full --show-leak-kinds=definite,indirect,possible \
    --errors-for-leak-kinds=definite,indirect,possible "$(cat "$CI_DIR/memcheck-bin")"
  echo "valgrind memcheck: no error, no leak"
}
bg_phase "valgrind memcheck (tests/memcheck.rs: instantiate/free, FMU states, serialization)" memcheck
phase "pytest" "$py" -m pytest tests/python -q -p no:cacheprovider
wait_phase "valgrind memcheck (tests/memcheck.rs: instantiate/free, FMU states, serialization)"
phase "strict C masters (tests/c_master: FMI 2.0 CS and ME, FMI 3.0, DEController; ASan+UBSan, valgrind)" tests/c_master/run.sh "$py"
phase "instructions per step (tests/instructions/count.sh --check: callgrind over the C-ABI loop, default run within its budget)" \
  tests/instructions/count.sh --check --fmu target/fmu/DEActuator.fmu
wait_phase "wine root (tests/windows/wine_root.sh: Debian trixie with wine 10)"
phase "Windows: the win64 DLL's PE tables, and under wine 10 the strict C master and every output bit for bit against linux64 (tests/windows/run.sh)" \
  tests/windows/run.sh "$py"

wait_phase "cargo tools: cargo-deny, cargo-fuzz, cargo-mutants (tests/cargo_tools.sh)"
deny() {
  cargo fetch --locked --quiet
  cargo deny --workspace --offline --locked check licenses bans sources
}
phase "cargo deny: licenses, bans, sources (offline; advisories need the network: docs/dependencies.md)" deny

fuzz_crate() {
  cargo fmt --manifest-path fuzz/Cargo.toml -- --check
  cargo clippy --manifest-path fuzz/Cargo.toml --all-targets --quiet -- -D warnings
  cargo test --manifest-path fuzz/Cargo.toml --release --lib --quiet
}
phase "fuzz crate: fmt, clippy, unit tests" fuzz_crate
# The three FMI 2.0 plant targets keep their 60 s slice; the five of the FMI 3.0 face and
# DEController get 30 s each (two at a time: about 3 minutes in all).
phase "fuzzing (fuzz/run.sh: corpus and regressions replayed, then 60 s for each FMI 2.0 plant target, ${FUZZ_SECONDS:-30} s for each other)" \
  env FUZZ_SECONDS_OF="${FUZZ_SECONDS_OF:-fmu_state=60 call_sequence=60 strings=60}" fuzz/run.sh fuzz "${FUZZ_SECONDS:-30}"
phase "mutation testing of this change (tests/mutants.sh --in-diff: cargo-mutants on the lines of src/ changed since the merge base)" \
  env MUTANTS_MAX="${MUTANTS_MAX:-12}" tests/mutants.sh --in-diff
