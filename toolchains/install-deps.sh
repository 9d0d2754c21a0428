#!/usr/bin/env bash
# Installs the Debian 12 packages the tunnelslam build needs, only those
# missing. Non-interactive and idempotent; waits for the dpkg lock.
#   toolchains/install-deps.sh            build + test dependencies
#   toolchains/install-deps.sh --peers    also the benchmark peers (PCL, Open3D, Ceres)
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
for arg in "$@"; do
  case "$arg" in
    --peers) packages+=(libpcl-dev libopen3d-dev libceres-dev) ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "install-deps.sh: unknown option '$arg' (see --help)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
apt_opts=(-o DPkg::Lock::Timeout=600 -q -y)
"${sudo_cmd[@]}" apt-get "${apt_opts[@]}" update
"${sudo_cmd[@]}" apt-get "${apt_opts[@]}" install --no-install-recommends "${missing[@]}"
