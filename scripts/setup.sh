#!/usr/bin/env bash
# Installs (with apt) whatever facereg needs that this Debian 12 machine lacks,
# then configures and builds into build/. Safe to run again: it only installs
# what is missing and rebuilds incrementally.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  cmake g++ make pkg-config
  libinsighttoolkit5-dev libgdcm-dev   # ITK 5.2 + GDCM: DICOM/NRRD/NIfTI in
  libvtk9-dev                          # VTK 9.1: marching cubes, connectivity
  libdlib-dev libdlib-data             # dlib 19.24 + 68-landmark model
  libeigen3-dev libnanoflann-dev
  libpcl-dev                           # PCL 1.13: published-method baselines
  libcli11-dev nlohmann-json3-dev
  libgtest-dev libbenchmark-dev
  doxygen                              # API reference from the public headers (Docs.* tests)
  clang libfuzzer-14-dev               # libFuzzer targets (scripts/fuzz.sh)
  libpng-dev libjpeg-dev
  librosbag-storage-dev libsensor-msgs-dev   # ROS 1 bag reader/writer: RealSense .bag recordings
  libroslz4-dev liblz4-dev libbz2-dev        # the bag's LZ4 / bz2 chunks
  python3-rosbag                             # independent reading of the bag in tests
  libopenigtlink-dev openigtlink-examples  # OpenIGTLink 1.11; the examples' receiver is a test peer
  chromium                             # headless: the report test opens report.html
  time                                 # /usr/bin/time -v: peak memory in docs/benchmarks.md
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
