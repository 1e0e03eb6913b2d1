#!/usr/bin/env bash
# Fetches Debian's own kernel for the SocketCAN VM into a build folder (never installs it):
#   fetch_kernel.sh OUT_DIR PYTHON
# apt-get download of the package linux-image-amd64 depends on (cached in OUT_DIR/deb), unpacked
# with dpkg-deb (only /boot/vmlinuz-* and the CAN modules), vmlinux extracted for PVH boot.
# Writes OUT_DIR/vmlinux, OUT_DIR/modules/*.ko and OUT_DIR/kernel.version (the stamp).
set -euo pipefail
out=$1
python=${2:-python3}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out/deb"

pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}' || true)
if [[ -z "$pkg" ]]; then
  if [[ $(id -u) -eq 0 ]]; then
    echo "vm kernel: package lists missing or stale: apt-get update" >&2
    apt-get update -qq
    pkg=$(apt-cache depends linux-image-amd64 | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
  fi
fi
if [[ -z "$pkg" ]]; then
  echo "vm kernel: cannot resolve linux-image-amd64 (run 'apt-get update' as root)" >&2
  exit 1
fi
# 9p.ko: the last module added (a folder unpacked before it is unpacked again).
if [[ -f "$out/kernel.version" && "$(cat "$out/kernel.version")" == "$pkg" && -f "$out/vmlinux" &&
      -f "$out/modules/9p.ko" ]]; then
  exit 0  # already unpacked
fi

deb=$(ls "$out/deb/${pkg}"_*.deb 2>/dev/null | head -n1 || true)
if [[ -z "$deb" ]]; then
  echo "vm kernel: apt-get download $pkg (about 70 MB, once per build folder)" >&2
  (cd "$out/deb" && apt-get download "$pkg" 2>&1 | grep -v "^W: Download is performed unsandboxed" >&2) ||
    { echo "vm kernel: apt-get download $pkg failed" >&2; exit 1; }
  deb=$(ls "$out/deb/${pkg}"_*.deb | head -n1)
fi

root="$out/root"
rm -rf "$root" "$out/modules"
mkdir -p "$root" "$out/modules"
dpkg-deb --fsys-tarfile "$deb" |
  tar -x -C "$root" --wildcards './boot/vmlinuz-*' './lib/modules/*/kernel/net/can/*' \
      './lib/modules/*/kernel/drivers/net/can/*' './lib/modules/*/kernel/drivers/virtio/*' \
      './lib/modules/*/kernel/net/9p/*' './lib/modules/*/kernel/fs/9p/*' \
      './lib/modules/*/kernel/fs/netfs/*' './lib/modules/*/kernel/fs/fscache/*'
# The CAN modules, and virtio-pci with 9p for tests that read host folders (HOST_FS).
for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko \
         drivers/net/can/vcan.ko drivers/net/can/sja1000/sja1000.ko \
         drivers/net/can/sja1000/kvaser_pci.ko drivers/virtio/virtio_ring.ko \
         drivers/virtio/virtio.ko drivers/virtio/virtio_pci_modern_dev.ko \
         drivers/virtio/virtio_pci_legacy_dev.ko drivers/virtio/virtio_pci.ko net/9p/9pnet.ko \
         net/9p/9pnet_virtio.ko fs/netfs/netfs.ko fs/fscache/fscache.ko fs/9p/9p.ko; do
  f=$(ls "$root"/lib/modules/*/kernel/$m 2>/dev/null | head -n1 || true)
  if [[ -z "$f" ]]; then
    echo "vm kernel: $pkg has no $m" >&2
    exit 1
  fi
  cp "$f" "$out/modules/"
done
"$python" "$here/extract_vmlinux.py" "$root"/boot/vmlinuz-* "$out/vmlinux"
rm -rf "$root"
echo "$pkg" > "$out/kernel.version"
echo "vm kernel: $pkg ready in $out" >&2
