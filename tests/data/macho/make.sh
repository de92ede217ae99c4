#!/usr/bin/env bash
# Rebuilds the two Mach-O dylibs of the packager's tests (build/src/macho.rs) with the pinned
# zig of `cargo fmu` (target/tools/zig/, installed by the first `cargo fmu`): arm64 (signed
# ad hoc by the linker) and x86_64, install name @rpath/good.dylib, macOS 11.0, stripped.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
zig="${CARGO_FMU_TOOLS_DIR:-../../../target/tools}/zig/bin/python-zig"
export ZIG_GLOBAL_CACHE_DIR="${TMPDIR:-/tmp}/macho-fixture-zig-cache" ZIG_LOCAL_CACHE_DIR="${TMPDIR:-/tmp}/macho-fixture-zig-cache"
for arch in aarch64 x86_64; do
  "$zig" cc -target "$arch-macos.11.0-none" -O2 -shared -fvisibility=hidden good.c -o "good-$arch.dylib" \
    -Wl,-install_name,@rpath/good.dylib -Wl,-x -Wl,-S
done
