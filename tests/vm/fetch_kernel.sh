#!/bin/bash
# Fetches the Debian kernel the VM tests boot, and only the parts they need: vmlinuz, the CAN modules and the
# virtual camera driver vivid with the media modules it needs (vm_camera).
# Usage: fetch_kernel.sh [CACHE_DIR]   (default: build/vm-kernel under the current directory)
# Prints the cache directory's path as its last line. Quick when cached: nothing is downloaded again.
#
# Why this kernel: linux-image-amd64 (the standard Debian kernel) ships can, can-raw, can-gw, can-dev, vcan and
# vxcan as uncompressed modules; linux-image-cloud-amd64 has no CAN at all. It also ships vivid, the kernel's
# virtual V4L2 camera (drivers/media/test-drivers), uncompressed too (6.1: .ko; a kernel shipping .ko.xz
# would need xz -d here, and this script fails naming the missing file instead). The package is downloaded, never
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

# vivid and its dependencies, in load order. Each one's `depends=` (its .modinfo, what modinfo -F depends
# prints; checked below, so a kernel whose modules need something else fails here rather than at insmod in
# the VM) lists only modules before it. On 6.1.0: vivid needs videobuf2-v4l2, cec, videodev, v4l2-dv-timings,
# mc, v4l2-tpg, videobuf2-dma-contig, videobuf2-common, videobuf2-vmalloc; cec needs rc-core; videobuf2-vmalloc
# and -dma-contig need videobuf2-memops.
v4l2_module_paths=(
  kernel/drivers/media/mc/mc.ko
  kernel/drivers/media/v4l2-core/videodev.ko
  kernel/drivers/media/rc/rc-core.ko
  kernel/drivers/media/cec/core/cec.ko
  kernel/drivers/media/common/v4l2-tpg/v4l2-tpg.ko
  kernel/drivers/media/v4l2-core/v4l2-dv-timings.ko
  kernel/drivers/media/common/videobuf2/videobuf2-common.ko
  kernel/drivers/media/common/videobuf2/videobuf2-v4l2.ko
  kernel/drivers/media/common/videobuf2/videobuf2-memops.ko
  kernel/drivers/media/common/videobuf2/videobuf2-vmalloc.ko
  kernel/drivers/media/common/videobuf2/videobuf2-dma-contig.ko
  kernel/drivers/media/test-drivers/vivid/vivid.ko
)
# What the cache holds: a cache made for fewer modules (the CAN-only one, before vm_camera) is re-extracted.
cache_contents=can+v4l2-vivid

kernel_package=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
if [ -z "$kernel_package" ]; then
  echo "fetch_kernel: apt-cache knows no linux-image-amd64; running apt-get update" >&2
  apt-get update -q >/dev/null
  kernel_package=$(apt-cache depends linux-image-amd64 | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
fi
[ -n "$kernel_package" ] || { echo "fetch_kernel: cannot resolve the kernel package of linux-image-amd64" >&2; exit 1; }
kernel_version=${kernel_package#linux-image-}

stamp="$cache_dir/$kernel_version.$cache_contents.complete"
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

echo "fetch_kernel: extracting vmlinuz, the CAN modules and vivid with its media modules from $(basename "$deb")" >&2
extract_dir="$cache_dir/extract"
rm -rf "$extract_dir"
mkdir -p "$extract_dir"
members=("./boot/vmlinuz-$kernel_version")
for m in "${can_module_paths[@]}" "${v4l2_module_paths[@]}"; do members+=("./lib/modules/$kernel_version/$m"); done
dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$extract_dir" "${members[@]}" ||
  { echo "fetch_kernel: $kernel_package lacks one of: ${members[*]}" >&2; exit 1; }

cp "$extract_dir/boot/vmlinuz-$kernel_version" "$cache_dir/vmlinuz"
mkdir -p "$cache_dir/modules"
rm -f "$cache_dir"/modules/*
for m in "${can_module_paths[@]}" "${v4l2_module_paths[@]}"; do cp "$extract_dir/lib/modules/$kernel_version/$m" "$cache_dir/modules/"; done
# The load order /init follows (tests/vm/run_in_vm.sh --vivid), after checking every module's dependencies
# come before it. The .modinfo strings are NUL-separated; modinfo (kmod) is not needed on the host.
loaded=" "
for m in "${v4l2_module_paths[@]}"; do
  name=$(basename "$m" .ko)
  # awk reads to the end: a reader that quits early would make tr die of SIGPIPE, a failure under pipefail.
  deps=$(tr '\0' '\n' <"$cache_dir/modules/$name.ko" | awk '/^depends=/ && !seen { seen = 1; sub(/^depends=/, ""); gsub(/,/, " "); print }')
  for d in $deps; do
    case $loaded in
      *" $d "*) ;;
      *) echo "fetch_kernel: $name depends on $d, which is not loaded before it: fix v4l2_module_paths" >&2; exit 1 ;;
    esac
  done
  loaded="$loaded$name "
done
printf '%s\n' $loaded >"$cache_dir/modules/v4l2.order"
rm -rf "$extract_dir" "$deb"
echo "$kernel_version" >"$cache_dir/version"
rm -f "$cache_dir"/*.complete
touch "$stamp"
echo "fetch_kernel: $kernel_version ready: $(ls "$cache_dir/modules" | tr '\n' ' ')" >&2
echo "$cache_dir"
