#!/bin/bash
# emulate.sh - runs an x86-64 Linux program on an emulated CPU with AVX-512 (Bochs 2.7's
# corei7_skylake_x: AVX-512 F, BW, CD, DQ, VL), for machines without it: boots Debian's kernel
# from a GRUB rescue ISO with a per-run initramfs (busybox-static, PROGRAM, every library ldd
# lists, the -f files). Needs bochs, bochsbios, vgabios, linux-image-amd64, grub-pc-bin,
# xorriso, mtools, busybox-static (scripts/avx512/check.sh installs them). The guest runs
# about 40-55 million instructions a second after a boot of about 2.3 minutes; times measured
# inside it mean nothing.
#
# Usage: emulate.sh [-e NAME=VALUE]... [-f HOSTFILE[:GUESTPATH]]... [-v] [-k] [--] PROGRAM [ARGS...]
#   -e NAME=VALUE   an environment variable for PROGRAM (the guest's is otherwise PATH=/bin HOME=/tmp)
#   -f HOST[:GUEST] copy a file into the guest (GUEST defaults to HOST's absolute path)
#   -v              copy the guest's kernel console and Bochs' warnings to stderr at the end
#   -k              keep the work directory
# PROGRAM runs in /tmp (a RAM disk); its stdout and stderr, merged in order, come out on
# stdout (over the guest's second serial port, so no kernel message mixes in), and emulate.sh
# exits with its status: 124 on the wall-clock limit, 125 when the guest or Bochs fails.
#
# Environment: AVX512EMU_TIMEOUT (seconds, 1200), AVX512EMU_CPU (corei7_skylake_x),
# AVX512EMU_MEM (MiB, 1024), AVX512EMU_IPS (guest clock scale only), AVX512EMU_KERNEL (newest
# /boot/vmlinuz-*), AVX512EMU_KARGS (more kernel arguments), AVX512EMU_TMP (work directory's
# parent, a temporary folder), AVX512EMU_DEBUG=1 (the guest's FPU and XSAVE boot lines).
#
# What the guest needs that is not obvious:
# - Bochs 2.7 reports the compacted XSAVE area's size wrongly (CPUID 0xD.1), so Linux 6.1
#   turns XSAVE off, and with it AVX and AVX-512; `noxsaves clearcpuid=321,323` (no XSAVEC, no
#   XSAVES) makes it use the standard layout, which Bochs gets right.
# - Debian's Bochs has no `nogui` display: an RFB display nobody connects to (timeout=0).
# - Its bochs-bin has the debugger built in and stops at a prompt: `-rc` answers "c", "q".
# - Its sound drivers default to ALSA, and on a host with ALSA's libraries but no sound card
#   Bochs aborts at start ("buffer overflow detected"): the guest gets the dummy drivers.
# - The guest's power-off is a Bochs "panic" (action=fatal), which ends Bochs: expected.
set -euo pipefail

TIMEOUT=${AVX512EMU_TIMEOUT:-1200}
CPU_MODEL=${AVX512EMU_CPU:-corei7_skylake_x}
MEM=${AVX512EMU_MEM:-1024}
IPS=${AVX512EMU_IPS:-200000000}
KERNEL=${AVX512EMU_KERNEL:-$(ls -1v /boot/vmlinuz-* 2>/dev/null | tail -n1)}
TMPPARENT=${AVX512EMU_TMP:-${TMPDIR:-/tmp}}

ENVS=()
FILES=()
VERBOSE=0
KEEP=0
while [ $# -gt 0 ]; do
  case "$1" in
    -e) [ $# -ge 2 ] || { echo "run.sh: -e needs NAME=VALUE" >&2; exit 125; }
        case "$2" in *=*) ;; *) echo "run.sh: -e needs NAME=VALUE, got '$2'" >&2; exit 125;; esac
        ENVS+=("$2"); shift 2;;
    -e*) ENVS+=("${1#-e}"); shift;;
    -f) FILES+=("$2"); shift 2;;
    -v) VERBOSE=1; shift;;
    -k) KEEP=1; shift;;
    --) shift; break;;
    -h|--help) sed -n '2,22p' "$0" >&2; exit 0;;
    -*) echo "run.sh: unknown option $1" >&2; exit 125;;
    *) break;;
  esac
done
[ $# -ge 1 ] || { echo "usage: run.sh [-e NAME=VALUE]... [-f HOST[:GUEST]]... [-v] PROGRAM [ARGS...]" >&2; exit 125; }
PROG=$1; shift
if [[ "$PROG" != */* ]]; then PROG=$(command -v "$PROG" || echo "$PROG"); fi
[ -f "$PROG" ] || { echo "run.sh: program not found: $PROG" >&2; exit 125; }
PROG=$(readlink -f "$PROG")
[ -n "$KERNEL" ] && [ -f "$KERNEL" ] || { echo "run.sh: no kernel (install linux-image-amd64 or set AVX512EMU_KERNEL)" >&2; exit 125; }
for t in bochs grub-mkrescue xorriso cpio gzip; do
  command -v $t >/dev/null || { echo "run.sh: missing tool $t" >&2; exit 125; }
done
[ -x /bin/busybox ] || { echo "run.sh: missing /bin/busybox (apt-get install busybox-static)" >&2; exit 125; }

mkdir -p "$TMPPARENT"
W=$(mktemp -d "$TMPPARENT/avx512emu.XXXXXX")
BOCHS_PID=
cleanup() {
  if [ -n "$BOCHS_PID" ] && kill -0 "$BOCHS_PID" 2>/dev/null; then
    kill "$BOCHS_PID" 2>/dev/null || true; sleep 0.5; kill -9 "$BOCHS_PID" 2>/dev/null || true
  fi
  if [ "$KEEP" = 1 ]; then echo "[avx512emu] work dir kept: $W" >&2; else rm -rf "$W"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

T0=$(date +%s.%N)
log() { echo "[avx512emu] $*" >&2; }

# ---------------------------------------------------------------- initramfs
R=$W/root
mkdir -p "$R"/{bin,proc,sys,dev,tmp,prog,etc}
cp /bin/busybox "$R/bin/busybox"

copy_in() { # host-path guest-path
  local src=$1 dst=$2
  mkdir -p "$R$(dirname "$dst")"
  cp -L "$src" "$R$dst"
}
add_with_libs() { # host-file: copy libraries ldd lists (and the loader) at their paths
  local f=$1 line lib
  if ldd "$f" >/dev/null 2>&1; then
    while read -r line; do
      case "$line" in
        *"=> not found"*) log "WARNING: library not found: $line";;
        *"=>"*) lib=$(echo "$line" | sed -E 's/.*=> ([^ ]+) .*/\1/');;
        /*) lib=$(echo "$line" | awk '{print $1}');;
        *) lib=;;
      esac
      if [ -n "${lib:-}" ] && [ -f "$lib" ] && [ ! -e "$R$lib" ]; then
        copy_in "$lib" "$lib"
        # also make it reachable via its canonical path (e.g. /lib -> /usr/lib)
        local real; real=$(readlink -f "$lib")
        [ -e "$R$real" ] || copy_in "$real" "$real"
      fi
      lib=
    done < <(ldd "$f" 2>/dev/null)
  fi
}

[ -n "${AVX512EMU_DEBUG:-}" ] && touch "$R/debug"
GPROG=/prog/$(basename "$PROG")
copy_in "$PROG" "$GPROG"
chmod +x "$R$GPROG"
add_with_libs "$PROG"
# Debian's merged /usr: /lib64 -> usr/lib64 etc. are handled by copying both paths.
for spec in "${FILES[@]+"${FILES[@]}"}"; do
  h=${spec%%:*}; g=${spec#*:}; [ "$spec" = "$h" ] && g=$(readlink -f "$h")
  copy_in "$h" "$g"
  [ -x "$h" ] && add_with_libs "$h"
done

# single-quote a string for sh
q() { printf "'%s'" "$(printf '%s' "$1" | sed "s/'/'\\\\''/g")"; }
{
  printf 'set --'
  printf ' %s' "$(q PATH=/bin)" "$(q HOME=/tmp)"
  for e in "${ENVS[@]+"${ENVS[@]}"}"; do printf ' %s' "$(q "$e")"; done
  printf ' %s' "$(q "$GPROG")"
  for a in "$@"; do printf ' %s' "$(q "$a")"; done
  printf '\n'
} > "$R/runargs.sh"

cat > "$R/init" <<'EOF'
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t tmpfs tmp /tmp
# program output channel = COM2, raw (no \n -> \r\n translation)
stty -F /dev/ttyS1 115200 raw -echo -onlcr 2>/dev/null
echo "AVX512EMU-CPUFLAGS: $(grep -o 'avx512[a-z0-9_]*' /proc/cpuinfo | sort -u | tr '\n' ' ')"
echo "AVX512EMU-MODEL: $(grep -m1 'model name' /proc/cpuinfo)"
if [ -e /debug ]; then
  dmesg | grep -i -E 'fpu|xsave|xstate|avx|cpuid|microcode|smpboot|Calibrat|clocksource' 
  grep -m1 '^flags' /proc/cpuinfo
fi
echo "AVX512EMU-UPTIME-BEFORE: $(cut -d' ' -f1 /proc/uptime)"
. /runargs.sh
echo "AVX512EMU-BEGIN"
cd /tmp
env -i "$@" </dev/null >/dev/ttyS1 2>&1
rc=$?
echo "AVX512EMU-UPTIME-AFTER: $(cut -d' ' -f1 /proc/uptime)"
echo "EXIT=$rc"
echo "EXIT=$rc" >/dev/ttyS1
sync
poweroff -f
sleep 1000
EOF
chmod +x "$R/init"

mkdir -p "$W/iso/boot/grub"
( cd "$R" && find . | cpio -o -H newc --quiet ) | gzip -1 > "$W/iso/initrd.gz"
cp "$KERNEL" "$W/iso/vmlinuz"
cat > "$W/iso/boot/grub/grub.cfg" <<EOF
set timeout=0
set default=0
menuentry avx512emu {
  linux /vmlinuz console=ttyS0,115200 quiet loglevel=3 rdinit=/init noxsaves clearcpuid=321,323 ${AVX512EMU_KARGS:-} mitigations=off nokaslr panic=-1 tsc=reliable no_timer_check acpi=on nomodeset i8042.noaux i8042.nokbd
  initrd /initrd.gz
}
EOF
grub-mkrescue -o "$W/boot.iso" "$W/iso" >"$W/grub-mkrescue.log" 2>&1 || { cat "$W/grub-mkrescue.log" >&2; exit 125; }

# ---------------------------------------------------------------- bochs
BXSHARE=/usr/share/bochs
cat > "$W/bochsrc" <<EOF
display_library: rfb, options="timeout=0"
romimage: file=$BXSHARE/BIOS-bochs-latest
vgaromimage: file=$BXSHARE/VGABIOS-lgpl-latest
memory: guest=$MEM, host=$MEM
cpu: model=$CPU_MODEL, count=1, ips=$IPS, reset_on_triple_fault=0, ignore_bad_msrs=1
ata0: enabled=1, ioaddr1=0x1f0, ioaddr2=0x3f0, irq=14
ata0-slave: type=cdrom, path=$W/boot.iso, status=inserted
boot: cdrom
clock: sync=none, time0=local
com1: enabled=1, mode=file, dev=$W/console.txt
com2: enabled=1, mode=file, dev=$W/output.txt
mouse: enabled=0
speaker: enabled=0
sound: waveoutdrv=dummy, waveindrv=dummy, midioutdrv=dummy
log: $W/bochs.log
panic: action=fatal
error: action=report
info: action=ignore
debug: action=ignore
EOF
: > "$W/console.txt"; : > "$W/output.txt"
T1=$(date +%s.%N)
# stdin from /dev/null: never block on a prompt
printf 'c\nq\n' > "$W/debugger.rc"   # this bochs-bin has the debugger built in: auto-continue
bochs -q -f "$W/bochsrc" -rc "$W/debugger.rc" </dev/null >"$W/bochs.stdout" 2>&1 &
BOCHS_PID=$!

deadline=$(( $(date +%s) + TIMEOUT ))
status=timeout
TB=
while :; do
  if [ -z "$TB" ] && grep -qa 'AVX512EMU-BEGIN' "$W/console.txt" 2>/dev/null; then TB=$(date +%s.%N); fi
  if grep -qa '^EXIT=' "$W/console.txt" 2>/dev/null; then status=done; break; fi
  if grep -qa 'Kernel panic' "$W/console.txt" 2>/dev/null; then sleep 1; status=panic; break; fi
  if ! kill -0 "$BOCHS_PID" 2>/dev/null; then
    grep -qa '^EXIT=' "$W/console.txt" && status=done || status=bochs-died
    break
  fi
  [ "$(date +%s)" -lt "$deadline" ] || break
  sleep 0.5
done
T2=$(date +%s.%N)
# give bochs a moment to exit by itself via poweroff, then kill it
for i in 1 2 3 4 5 6; do kill -0 "$BOCHS_PID" 2>/dev/null || break; sleep 0.5; done
if kill -0 "$BOCHS_PID" 2>/dev/null; then kill "$BOCHS_PID" 2>/dev/null || true; sleep 0.5; kill -9 "$BOCHS_PID" 2>/dev/null || true; fi
wait "$BOCHS_PID" 2>/dev/null || true
BOCHS_PID=

# program output: everything on COM2 before our own EXIT marker line
out=$W/output.txt
if [ "$status" = done ]; then
  # strip the trailing "EXIT=<rc>\n" we appended
  python3 - "$out" <<'PY' 2>/dev/null || sed '$d' "$out"
import sys,re
d=open(sys.argv[1],'rb').read()
m=re.search(rb'EXIT=-?\d+\n?\Z',d)
if m: d=d[:m.start()]
sys.stdout.buffer.write(d)
PY
else
  cat "$out"
fi

flags=$(grep -a 'AVX512EMU-CPUFLAGS' "$W/console.txt" | tr -d '\r' | head -n1 || true)
[ -n "$flags" ] && log "guest ${flags#AVX512EMU-}"
if [ "$VERBOSE" = 1 ]; then
  log "---- guest console ----"; tr -d '\r' < "$W/console.txt" >&2; log "---- end console ----"
  log "---- bochs log (non-info) ----"; grep -av 'i\[' "$W/bochs.log" | tail -n 30 >&2 || true
fi
up1=$(grep -a 'AVX512EMU-UPTIME-BEFORE' "$W/console.txt" | tr -d '\r' | awk '{print $2}' || true)
up2=$(grep -a 'AVX512EMU-UPTIME-AFTER' "$W/console.txt" | tr -d '\r' | awk '{print $2}' || true)
log "$(awk -v a="$T0" -v b="$T1" -v c="$T2" -v d="${TB:-$T2}" 'BEGIN{printf "wall: prepare %.1fs, bochs boot+run %.1fs (boot %.1fs, program %.1fs)", b-a, c-b, d-b, c-d}') (guest uptime before/after program: ${up1:-?}/${up2:-?} s at ips=$IPS)"

case $status in
  done)
    rc=$(grep -a '^EXIT=' "$W/console.txt" | head -n1 | tr -d '\r' | sed 's/^EXIT=//')
    exit "$rc";;
  timeout) log "TIMEOUT after ${TIMEOUT}s (set AVX512EMU_TIMEOUT)"; [ "$VERBOSE" = 1 ] || tail -n 20 "$W/console.txt" | tr -d '\r' >&2; exit 124;;
  panic) log "guest kernel panic:"; tail -n 40 "$W/console.txt" | tr -d '\r' >&2; exit 125;;
  *) log "bochs exited without EXIT marker:"; tail -n 20 "$W/bochs.stdout" >&2; { grep -av "i\[" "$W/bochs.log" 2>/dev/null | tail -n 20 >&2 || true; }; tail -n 20 "$W/console.txt" | tr -d '\r' >&2; exit 125;;
esac
