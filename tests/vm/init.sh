#!/bin/busybox sh
# /init of the SocketCAN test VM: mounts, CAN modules, vcan0 up, then /test/test.sh with set -e
# semantics. The result leaves through the console (marker line) and the isa-debug-exit device
# (qemu's exit status = 2 * byte + 1: 3 = pass, 5 = fail; run_vm.sh checks both).
/bin/busybox --install -s /bin
export PATH=/test/bin:/usr/bin:/bin:/sbin:/usr/sbin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev 2>/dev/null
mount -t tmpfs tmpfs /tmp

finish() {  # finish BYTE MESSAGE
  echo "TJC_VM_RESULT: $2"
  printf "\\$(printf '%03o' "$1")" | dd of=/dev/port bs=1 seek=244 count=1 2>/dev/null
  sleep 1
  poweroff -f
}

for m in can can-raw can-dev vcan; do
  insmod /lib/modules/$m.ko || finish 2 "FAIL (insmod $m.ko)"
done
if grep -q "tjc.kvaser" /proc/cmdline; then
  for m in sja1000 kvaser_pci; do
    insmod /lib/modules/$m.ko || finish 2 "FAIL (insmod $m.ko)"
  done
fi
ip link set lo up
ip link add dev vcan0 type vcan && ip link set vcan0 up || finish 2 "FAIL (vcan0 setup)"

# Host folders (run_vm.sh --share, tjc.share=DIR,DIR...), read-only over virtio 9p, each at its
# own path in a root at /host (the first is the host's /usr): `chroot /host python3 ...` runs the
# host's programs on the guest's kernel, vcan0 and /dev, with a tmpfs /tmp.
share=$(tr ' ' '\n' < /proc/cmdline | sed -n 's/^tjc\.share=//p')
if [ -n "$share" ]; then
  for m in virtio_ring virtio virtio_pci_modern_dev virtio_pci_legacy_dev virtio_pci 9pnet \
           9pnet_virtio netfs fscache 9p; do
    insmod /lib/modules/$m.ko || finish 2 "FAIL (insmod $m.ko)"
  done
  i=0
  for d in $(echo "$share" | tr ',' ' '); do
    mkdir -p "/host$d"
    mount -t 9p -o trans=virtio,version=9p2000.L,ro,cache=loose,msize=262144 "host$i" "/host$d" ||
      finish 2 "FAIL (mount of the host's $d)"
    i=$((i + 1))
  done
  for l in bin lib lib64 sbin; do ln -s "usr/$l" "/host/$l"; done  # merged /usr, as Debian 12
  mkdir -p /host/proc /host/sys /host/dev /host/tmp /host/etc
  mount -t proc proc /host/proc
  mount -t sysfs sysfs /host/sys
  mount -o bind /dev /host/dev
  mount -t tmpfs tmpfs /host/tmp
fi

echo "TJC_VM_BEGIN"
cd /test
sh -e ./test.sh
rc=$?
if [ $rc -eq 0 ]; then
  finish 1 "PASS"
else
  finish 2 "FAIL (test.sh exit status $rc)"
fi
