#!/bin/sh
# Seeds each fuzz target's corpus with the fixtures the test suites leave in /tmp (run ctest
# first) and the regression inputs of tests/fuzz/regressions, then runs the targets one at a
# time at low priority for SECONDS each (default 180). Findings go to build/fuzz/findings.
#   cmake --preset fuzz && cmake --build --preset fuzz -j 2 && sh tests/fuzz/run.sh [SECONDS] [KIND...]
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$root/build/fuzz
seconds=${1:-180}
[ $# -gt 0 ] && shift
kinds=${*:-nrrd nifti metaimage off obj ply stl vtk}
# Each input is written to a file; tmpfs keeps that from dominating the run.
[ -w /dev/shm ] && export TMPDIR=/dev/shm

patterns() {
  case $1 in
    nrrd) echo '*.nrrd *.nhdr' ;;
    nifti) echo '*.nii *.nii.gz' ;;
    metaimage) echo '*.mha *.mhd' ;;
    *) echo "*.$1" ;;
  esac
}

for kind in $kinds; do
  corpus=$build/corpus/$kind
  mkdir -p "$corpus" "$build/findings"
  for pattern in $(patterns "$kind"); do
    find /tmp -maxdepth 2 -path '/tmp/refine-test-*' -name "$pattern" -type f -size -32k \
      2>/dev/null | while read -r f; do
      cp "$f" "$corpus/$(sha1sum <"$f" | cut -c1-16)"
    done
  done
  [ -d "$root/tests/fuzz/regressions/$kind" ] && cp "$root/tests/fuzz/regressions/$kind"/* "$corpus/"
  echo "== fuzz_$kind: $(ls "$corpus" | wc -l) seeds, ${seconds}s"
  nice -n 15 "$build/tests/fuzz/fuzz_$kind" -max_total_time="$seconds" -max_len=16384 \
    -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$build/findings/$kind-" "$corpus" 2>&1 |
    grep -E 'stat::number_of_executed_units|ERROR|SUMMARY|Test unit written|^#[0-9]+ *DONE' || true
done
rm -rf "${TMPDIR:-/tmp}"/refine-fuzz-*
