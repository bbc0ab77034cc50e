#!/usr/bin/env bash
# The AVX-512 path on a machine without AVX-512: boots an emulated AVX-512 CPU once
# (scripts/avx512/emulate.sh) and there runs the intersection crate's test that holds the one-ray
# traversal's AVX-512 copy to the AVX2 copy's hits, bit for bit, then renders every scene of
# scenes/ with the packet engine (fast and compact trees, and Möller–Trumbore: each runs the
# AVX-512 copy for its scattered rays), and fails unless every image equals, byte for byte, the
# one this machine renders with its own kernels. On a CPU with AVX-512 it runs the same test
# and renders natively, against OCTORAY_ISA=avx2 renders, without the emulator.
#
# usage: scripts/avx512/check.sh        (builds what it needs; installs the emulator's packages
#                                         with apt-get when they are missing and it runs as root)
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
WIDTH=${WIDTH:-64}
TEST=accel::bvh8::traversal1::tests::the_avx512_copy_finds_the_avx2_copys_hits

cargo build --release --quiet
bin=$ROOT/target/release/octoray
tests=$(cargo test --profile test-opt -p octoray-intersect --lib --no-run --message-format=json 2>/dev/null |
  python3 -c 'import json,sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == "octoray_intersect" and m["profile"]["test"]:
        print(m["executable"])')
[ -x "$tests" ] || { echo "check.sh: no test binary for octoray-intersect" >&2; exit 1; }

W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
scenes=$(find scenes -name '*.toml' -o -name '*.nff' | sort)

# The guest's script (busybox sh): the test, then one line per render: "sha256  name".
cat > "$W/guest.sh" <<EOF
#!/bin/sh
set -e
grep -q avx512vl /proc/cpuinfo || { echo "no avx512vl in the guest"; exit 2; }
/prog/tests $TEST --exact --nocapture > /tmp/test.txt 2>&1 || true
grep -v "^\$" /tmp/test.txt | sed 's/^/test: /'
grep -q "test result: ok. 1 passed" /tmp/test.txt || { echo "test failed"; exit 3; }
/prog/octoray info /work/scenes/soft_shadow.toml --no-accel | grep '^kernels' | sed 's/^/info: /'
cd /work
EOF
render_lines() { # how each scene is rendered: name and arguments
  for s in $scenes; do
    n=$(echo "$s" | tr '/' '_')
    echo "$n.fast $s -q --width $WIDTH --accel fast --threads 1 --max-rays 1e15"
    echo "$n.compact $s -q --width $WIDTH --accel compact --threads 1 --max-rays 1e15"
    echo "$n.moeller $s -q --width $WIDTH --triangle-test moeller --threads 1 --max-rays 1e15"
  done
}
render_lines | while read -r name args; do
  echo "/prog/octoray render $args -o /tmp/$name.pfm && sha256sum /tmp/$name.pfm | sed 's|/tmp/||'" >> "$W/guest.sh"
done

# Every render of render_lines on this machine with OCTORAY_ISA=$1, into $W/$1; their
# "sha256  name" lines, sorted, to stdout.
render_here() {
  mkdir -p "$W/$1"
  render_lines | while read -r name args; do
    # shellcheck disable=SC2086
    OCTORAY_ISA=$1 "$bin" render $args -o "$W/$1/$name.pfm"
  done
  (cd "$W/$1" && sha256sum -- *.pfm) | sed 's/ \*/  /' | sort
}

# What this machine's AVX2 kernels render (forced where it has AVX-512 itself).
render_here avx2 > "$W/want.txt"

if grep -q avx512vl /proc/cpuinfo; then
  echo "== this CPU has AVX-512: native run" >&2
  "$tests" "$TEST" --exact | tee "$W/test.txt"
  grep -q "test result: ok. 1 passed" "$W/test.txt"
  render_here avx512 > "$W/got.txt"
else
  for p in bochs grub-mkrescue xorriso busybox; do
    command -v "$p" >/dev/null || need=1
  done
  if [ -n "${need:-}" ] || ! ls /boot/vmlinuz-* >/dev/null 2>&1; then
    [ "$(id -u)" = 0 ] || { echo "check.sh: the emulator's packages are missing; run as root to install them" >&2; exit 1; }
    echo "== installing the emulator (bochs, a kernel, grub, xorriso, busybox-static)" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends bochs bochsbios vgabios \
      linux-image-amd64 grub-pc-bin grub-common xorriso mtools busybox-static cpio >/dev/null
  fi
  files=(-f "$tests:/prog/tests" -f "$bin:/prog/octoray")
  while read -r f; do files+=(-f "$ROOT/$f:/work/$f"); done < <(find scenes -type f)
  echo "== booting the emulated AVX-512 CPU ($(echo "$scenes" | wc -w) scenes, 3 renders each)" >&2
  bash scripts/avx512/emulate.sh "${files[@]}" -- "$W/guest.sh" > "$W/guest.txt" ||
    { cat "$W/guest.txt"; echo "check.sh: the guest failed" >&2; exit 1; }
  grep -E '^(test|info): ' "$W/guest.txt" | grep -vE '^test: *$' >&2 || true
  grep -E '^[0-9a-f]{64}  ' "$W/guest.txt" | sort > "$W/got.txt"
fi

if ! diff -u "$W/want.txt" "$W/got.txt" >&2; then
  echo "check.sh: AVX-512 renders differ from AVX2's (above)" >&2
  exit 1
fi
echo "AVX-512 path: the test passed and all $(wc -l < "$W/got.txt") renders equal AVX2's byte for byte"
