#!/usr/bin/env bash
# refine-mesh's one entry point for a fresh Debian bookworm machine (run as root):
#   bash .ci/build.sh demo   install what is missing, build, run the paper's sphere demo
#   bash .ci/build.sh test   install what is missing, build, run the GoogleTest suites
#   bash .ci/build.sh build  install what is missing and build only
# Environment: PRESET=release|debug|sanitize (default release), JOBS (default nproc).
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-build}"
preset="${PRESET:-release}"
jobs="${JOBS:-$(nproc)}"

packages=(cmake g++ make libinsighttoolkit5-dev libopenmesh-dev libcli11-dev libspdlog-dev
          libgtest-dev libgdcm-tools zlib1g-dev libpng-dev nlohmann-json3-dev)
# The tests read every output format back with VTK's own readers and validate the report
# against its JSON schema, lint the Slicer XML and the man page (groff) and run the Snakemake
# workflow; the packaging test needs dpkg-shlibdeps and file. The real-scan bench
# (tests/real_scans, on with -DREFINE_REAL_SCAN_TESTS=ON) reads Debian's ch2 MR head and CGAL's
# skull CT, meshes them with VTK, nibabel and scikit-image, and checks the meshes with CGAL
# (cgal-mesh-check). The QC pages are opened in headless Chromium, and the workflow runs
# through sbatch on a single-node Slurm that a test starts (slurm-wlm, munge; about a minute
# to install all three).
[[ "$mode" == test ]] &&
  packages+=(python3-vtk9 python3-jsonschema libxml2-utils snakemake dpkg-dev file groff-base
             libcgal-dev mricron-data libcgal-demo python3-nibabel python3-skimage python3-scipy
             chromium slurm-wlm munge)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$jobs"
bin="build/$preset"

case "$mode" in
  build) ;;
  test)
    ctest --preset "$preset" -j "$jobs"
    ;;
  demo)
    out="$bin/demo"
    mkdir -p "$out"
    "$bin/make-phantom" -o "$out/sphere.nrrd" --mesh "$out/initial.off"
    "$bin/refine-mesh" "$out/sphere.nrrd" "$out/initial.off" --quality 0.8 \
      -o "$out/refined.off" --report "$out/report.json"
    echo "demo outputs in $out: refined.off, report.json"
    ;;
  *) echo "usage: $0 demo|test|build" >&2; exit 1 ;;
esac
