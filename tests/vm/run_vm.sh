#!/usr/bin/env bash
# Boots one SocketCAN test VM and reports its result:
#   run_vm.sh --name NAME --kernel VMLINUX --initrd INITRD --log LOG --timeout SECONDS [--kvaser]
#             [--share DIR]...
# Plain TCG emulation (no KVM), PVH boot of the uncompressed vmlinux with qboot (about 3 s).
# --kvaser adds two emulated Kvaser PCI cards (SJA1000) on one qemu CAN bus: can0 and can1.
# --share DIR gives the guest the host folder DIR read-only (virtio 9p): init.sh mounts each at
# its own path under /host, beside the host's /usr, for `chroot /host` (host programs: python3).
# Pass: qemu exits 3 (isa-debug-exit byte 1) and the log has "TJC_VM_RESULT: PASS". A guest that
# does not finish within --timeout is killed and reported as "VM hung". The guest log is printed
# either way (ctest shows it on failure, -V shows it always).
# TJC_VM_SLOWDOWN=N (2..20) gives the emulator 1/N of the time: qemu's process group is stopped
# for (N-1) * 10 ms after every 10 ms it runs, as on a host loaded N-fold; the guest's clock keeps
# wall time. The VM tests must pass at 5 (docs/SOCKETCAN.md): they may not need the emulated CPU
# to keep real time.
set -uo pipefail
name=vm kernel="" initrd="" log="" timeout_s=60 kvaser=0 qemu=${TJC_QEMU:-qemu-system-x86_64}
shares=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --name) name=$2; shift 2 ;;
    --kernel) kernel=$2; shift 2 ;;
    --initrd) initrd=$2; shift 2 ;;
    --log) log=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --kvaser) kvaser=1; shift ;;
    --share) shares+=("$2"); shift 2 ;;
    *) echo "run_vm.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
for f in "$kernel" "$initrd"; do
  [[ -f "$f" ]] || { echo "run_vm.sh: $name: missing $f (build the test's target first)" >&2; exit 2; }
done
slowdown=${TJC_VM_SLOWDOWN:-1}
[[ $slowdown =~ ^[0-9]+$ && $slowdown -ge 1 && $slowdown -le 20 ]] ||
  { echo "run_vm.sh: TJC_VM_SLOWDOWN=$slowdown: expected an integer 1..20" >&2; exit 2; }
[[ $timeout_s =~ ^[0-9]+$ && $timeout_s -ge 1 ]] ||
  { echo "run_vm.sh: --timeout $timeout_s: expected whole seconds >= 1" >&2; exit 2; }
bios=""
for b in /usr/share/qemu/qboot.rom /usr/share/seabios/qboot.rom; do
  [[ -f $b ]] && { bios="-bios $b"; break; }
done
# no_timer_check: the kernel's IO-APIC timer check counts timer interrupts against a delay loop;
# a guest that loses the host CPU during it (a loaded host) panics with "IO-APIC + timer doesn't
# work!" (seen at TJC_VM_SLOWDOWN=5). Virtualised guests skip it for that reason.
append="console=ttyS0 panic=-1 loglevel=4 quiet no_timer_check"
devices=()
if [[ $kvaser -eq 1 ]]; then
  append+=" tjc.kvaser=1"
  devices+=(-object can-bus,id=canbus0 -device kvaser_pci,canbus=canbus0
            -device kvaser_pci,canbus=canbus0)
fi
if [[ ${#shares[@]} -gt 0 ]]; then
  list=""
  for i in "${!shares[@]}"; do
    d=${shares[$i]}
    [[ -d $d && $d == /* && $d != *[,\ ]* ]] ||
      { echo "run_vm.sh: --share $d: expected an absolute folder path without ',' or blanks" >&2
        exit 2; }
    fs="local,path=$d,mount_tag=host$i,security_model=none,readonly=on,multidevs=remap"
    devices+=(-virtfs "$fs")
    list+="${list:+,}$d"
  done
  append+=" tjc.share=$list"
fi
: > "$log"
start=$(date +%s.%N)
# timeout runs qemu in a process group of its own (the group the slowdown stops and continues).
# shellcheck disable=SC2086
timeout -k 3 "$timeout_s" "$qemu" -M pc -m 256 -smp 1 -nodefaults -no-user-config \
  -display none -monitor none -serial "file:$log" -no-reboot $bios \
  -kernel "$kernel" -initrd "$initrd" -append "$append" \
  -device isa-debug-exit,iobase=0xf4,iosize=0x04 "${devices[@]}" </dev/null &
vm=$!
throttle=""
# Killed by ctest (its TIMEOUT): take the VM along, even while the slowdown has it stopped.
trap '[[ -n $throttle ]] && kill "$throttle"; kill -CONT -- "-$vm"; kill -- "-$vm"; exit 1' \
  TERM INT
if [[ $slowdown -gt 1 ]]; then
  off=$(awk -v n="$slowdown" 'BEGIN { printf "%.3f", (n - 1) * 0.01 }')
  # timeout's own alarm still fires in wall time while its group is stopped.
  ( while kill -0 "$vm" 2>/dev/null; do
      sleep 0.01; kill -STOP -- "-$vm" 2>/dev/null
      sleep "$off"; kill -CONT -- "-$vm" 2>/dev/null
    done ) &
  throttle=$!
  echo "run_vm.sh: $name at 1/$slowdown of the host's time (TJC_VM_SLOWDOWN)"
fi
wait "$vm"
status=$?
if [[ -n $throttle ]]; then
  kill "$throttle" 2>/dev/null
  wait "$throttle" 2>/dev/null
fi
elapsed=$(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN { printf "%.1f", e - s }')
echo "===== guest log ($name) ====="
cat "$log"
echo "===== end of guest log ($name, ${elapsed} s, qemu status $status) ====="
if [[ $status -eq 124 || $status -eq 137 ]]; then
  echo "VM hung: $name did not finish within ${timeout_s} s and was killed" \
       "(last guest line: $(tail -n1 "$log" | tr -d '\r'))"
  exit 1
fi
if [[ $status -eq 3 ]] && grep -q "^TJC_VM_RESULT: PASS" "$log"; then
  echo "$name: PASS"
  exit 0
fi
case $status in
  5) echo "$name: FAIL ($(grep -m1 '^TJC_VM_RESULT' "$log" | tr -d '\r'))" ;;
  0) echo "$name: FAIL (the guest powered off or panicked before reporting: see the log)" ;;
  1) echo "$name: FAIL (qemu itself failed to start or run: see its message above)" ;;
  *) echo "$name: FAIL (qemu exit status $status)" ;;
esac
exit 1
