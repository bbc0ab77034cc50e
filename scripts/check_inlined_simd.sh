#!/usr/bin/env bash
# Fails when a function of octoray's calls a vector intrinsic out of line: a function that does
# vector work without `#[target_feature]` (or an `#[inline(always)]` helper that was not
# inlined into one), which runs each AVX operation as a call (docs/architecture.md, "Vector
# code and the instruction set"). Usage: check_inlined_simd.sh [BINARY] (default
# target/release/octoray). Needs objdump (binutils).
set -euo pipefail
bin=${1:-target/release/octoray}
if ! command -v objdump >/dev/null; then
  apt-get install -y -q binutils >/dev/null
fi
# Public helpers a caller may use outside the kernels, where a call per operation costs nothing
# that matters (one per packet a user builds).
allowed='^octoray_intersect::geometry::ray8::Ray8::(from_rays|splat)$'
found=$(objdump -d --no-show-raw-insn -C "$bin" | awk '
  /^[0-9a-f]+ <.*>:$/ { fn = $0; sub(/^[0-9a-f]+ </, "", fn); sub(/>:$/, "", fn); next }
  /call/ && /core_arch/ && (fn !~ /(std_detect|compiler_builtins)::/) { print fn }' | sort -u | grep -Ev "$allowed" || true)
if [ -n "$found" ]; then
  echo "functions calling vector intrinsics out of line (missing #[target_feature] or #[inline(always)]):"
  echo "$found"
  exit 1
fi
echo "no vector intrinsic called out of line in $bin"
