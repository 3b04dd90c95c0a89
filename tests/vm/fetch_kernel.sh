#!/bin/bash
# Fetches the Debian kernel the VM tests boot, and only the parts they need: vmlinuz and the CAN modules.
# Usage: fetch_kernel.sh [CACHE_DIR]   (default: build/vm-kernel under the current directory)
# Prints the cache directory's path as its last line. Quick when cached: nothing is downloaded again.
#
# Why this kernel: linux-image-amd64 (the standard Debian kernel) ships can, can-raw, can-gw, can-dev, vcan and
# vxcan as uncompressed modules; linux-image-cloud-amd64 has no CAN at all. The package is downloaded, never
# installed (no postinst, no initramfs hooks, nothing changes on the host).
set -euo pipefail

cache_dir=${1:-build/vm-kernel}
mkdir -p "$cache_dir"
cache_dir=$(cd "$cache_dir" && pwd)

# Modules /init loads, in dependency order, and where the Debian package keeps them.
can_module_paths=(
  kernel/net/can/can.ko
  kernel/net/can/can-raw.ko
  kernel/net/can/can-gw.ko
  kernel/drivers/net/can/dev/can-dev.ko
  kernel/drivers/net/can/vcan.ko
  kernel/drivers/net/can/vxcan.ko
)

kernel_package=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
if [ -z "$kernel_package" ]; then
  echo "fetch_kernel: apt-cache knows no linux-image-amd64; running apt-get update" >&2
  apt-get update -q >/dev/null
  kernel_package=$(apt-cache depends linux-image-amd64 | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
fi
[ -n "$kernel_package" ] || { echo "fetch_kernel: cannot resolve the kernel package of linux-image-amd64" >&2; exit 1; }
kernel_version=${kernel_package#linux-image-}

stamp="$cache_dir/$kernel_version.complete"
if [ -f "$stamp" ]; then
  echo "fetch_kernel: $kernel_package already in $cache_dir" >&2
  echo "$cache_dir"
  exit 0
fi

echo "fetch_kernel: downloading $kernel_package (linux-image-amd64 depends on it) into $cache_dir" >&2
download() { (cd "$cache_dir" && apt-get download -q "$kernel_package" >&2); }
if ! download; then
  # The package lists may be older than the archive (a kernel update removed the .deb): refresh once.
  echo "fetch_kernel: download failed; apt-get update and one retry" >&2
  apt-get update -q >/dev/null
  download
fi
deb=$(ls "$cache_dir/${kernel_package}"_*.deb | head -n 1)

echo "fetch_kernel: extracting vmlinuz and the CAN modules from $(basename "$deb")" >&2
extract_dir="$cache_dir/extract"
rm -rf "$extract_dir"
mkdir -p "$extract_dir"
members=("./boot/vmlinuz-$kernel_version")
for m in "${can_module_paths[@]}"; do members+=("./lib/modules/$kernel_version/$m"); done
dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$extract_dir" "${members[@]}"

cp "$extract_dir/boot/vmlinuz-$kernel_version" "$cache_dir/vmlinuz"
mkdir -p "$cache_dir/modules"
for m in "${can_module_paths[@]}"; do cp "$extract_dir/lib/modules/$kernel_version/$m" "$cache_dir/modules/"; done
rm -rf "$extract_dir" "$deb"
echo "$kernel_version" >"$cache_dir/version"
rm -f "$cache_dir"/*.complete
touch "$stamp"
echo "fetch_kernel: $kernel_version ready: $(ls "$cache_dir/modules" | tr '\n' ' ')" >&2
echo "$cache_dir"
