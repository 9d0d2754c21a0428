#!/usr/bin/env bash
# Installs the Debian 12 packages the tunnelslam build needs, only those
# missing. Non-interactive and idempotent; waits for the dpkg lock.
#   toolchains/install-deps.sh            build + test dependencies
#   toolchains/install-deps.sh --peers    also the benchmark peers (PCL, Open3D, Ceres)
#   toolchains/install-deps.sh --fuzz     also clang and its sanitizer and libFuzzer
#                                         runtimes (`make fuzz`, tests/fuzz)
#   toolchains/install-deps.sh --cross aarch64
#                                         also the robot PC's cross build: Debian's
#                                         cross compiler, qemu-user, and an arm64
#                                         sysroot at $TSLAM_SYSROOT (default:
#                                         sysroot-arm64 beside the checkout)
set -euo pipefail

packages=(
  cmake g++ make pkg-config
  libeigen3-dev libnanoflann-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-features2d-dev
  libopencv-calib3d-dev libopencv-imgcodecs-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libzstd-dev liblz4-dev libbz2-dev
  libusb-1.0-0-dev libgpiod-dev
  catch2 libbenchmark-dev
  libsuitesparse-dev
  chromium  # test dependency: renders report.html headless (tests/export)
)
# Test dependency: node and npm run the official MCAP and ROS 2 libraries
# (tests/log, tests/ros2). Only where there is no node at all: a node from
# another source (NodeSource bundles npm) must not be replaced.
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)
cross_arch=""
while [ $# -gt 0 ]; do
  case "$1" in
    --peers) packages+=(libpcl-dev libopen3d-dev libceres-dev) ;;
    --fuzz) packages+=(clang-14 libclang-rt-14-dev) ;;  # libclang_rt.fuzzer, asan, ubsan
    --cross)
      [ $# -ge 2 ] || { echo "install-deps.sh: --cross needs an architecture (aarch64)" >&2; exit 2; }
      cross_arch="$2"; shift ;;
    --cross=*) cross_arch="${1#--cross=}" ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "install-deps.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
case "$cross_arch" in
  "") ;;
  aarch64|arm64) packages+=(crossbuild-essential-arm64 qemu-user mmdebstrap) ;;
  *) echo "install-deps.sh: --cross: only 'aarch64' is supported, not '$cross_arch'" >&2; exit 2 ;;
esac

# The arm64 libraries the robot build links, unpacked (not installed) into a
# sysroot folder: Debian 12's multiarch cannot hold the arm64 OpenCV and
# yaml-cpp development packages beside the amd64 ones.
sysroot_packages=(
  libc6-dev libstdc++-12-dev
  libeigen3-dev libnanoflann-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-features2d-dev
  libopencv-calib3d-dev libopencv-imgcodecs-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libzstd-dev liblz4-dev libbz2-dev
  libusb-1.0-0-dev libgpiod-dev
  catch2 libsuitesparse-dev
)
# mmdebstrap leaves device nodes in dev/ (ptmx, null, tty, shm/). `qemu-aarch64
# -L SYSROOT` opens a path inside the sysroot when it exists there: the
# sysroot's /dev/ptmx, outside any devpts mount, allocates no pseudo-terminal.
# Linking needs no device nodes: without them the host's /dev is used.
drop_device_nodes() {
  [ ! -e "$1/dev" ] || "${sudo_cmd[@]}" rm -rf "$1/dev"
}
make_sysroot() {
  local here sysroot stamp wanted
  here="$(cd "$(dirname "$0")/.." && pwd)"
  sysroot="${TSLAM_SYSROOT:-$(dirname "$here")/sysroot-arm64}"
  stamp="$sysroot/.tslam-sysroot"
  wanted="${sysroot_packages[*]}"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$wanted" ]; then
    echo "install-deps: arm64 sysroot present at $sysroot"
    drop_device_nodes "$sysroot"
    return
  fi
  echo "install-deps: unpacking the arm64 sysroot into $sysroot"
  rm -rf "$sysroot"
  "${sudo_cmd[@]}" mmdebstrap --arch=arm64 --variant=extract \
    --include="$(IFS=,; echo "${sysroot_packages[*]}")" bookworm "$sysroot" \
    "deb http://deb.debian.org/debian bookworm main" \
    "deb http://deb.debian.org/debian bookworm-updates main" \
    "deb http://deb.debian.org/debian-security bookworm-security main"
  # Absolute symlinks (libfoo.so -> /lib/...) would point into the host.
  find "$sysroot" -type l -lname '/*' | while read -r link; do
    "${sudo_cmd[@]}" ln -sfn "$(realpath -m --relative-to="$(dirname "$link")" "$sysroot$(readlink "$link")")" "$link"
  done
  # What update-alternatives would have linked (nothing is configured here).
  local lib="$sysroot/usr/lib/aarch64-linux-gnu"
  for alt in blas/libblas.so blas/libblas.so.3 lapack/liblapack.so lapack/liblapack.so.3; do
    [ -e "$lib/$alt" ] && "${sudo_cmd[@]}" ln -sfn "$alt" "$lib/$(basename "$alt")"
  done
  drop_device_nodes "$sysroot"
  echo "$wanted" | "${sudo_cmd[@]}" tee "$stamp" >/dev/null
}

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt_opts=(-o DPkg::Lock::Timeout=600 -q -y)
  "${sudo_cmd[@]}" apt-get "${apt_opts[@]}" update
  "${sudo_cmd[@]}" apt-get "${apt_opts[@]}" install --no-install-recommends "${missing[@]}"
fi
[ -z "$cross_arch" ] || make_sysroot
