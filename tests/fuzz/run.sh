#!/bin/sh
# Seeds each fuzz target's corpus with the fixtures the test suites leave in /tmp (run
# `REFINE_KEEP_TEST_FILES=1 ctest --preset release` first: otherwise they remove them), the
# regression inputs of tests/fuzz/regressions and the small valid files of
# tests/fuzz/seeds (one per encoding and layout the reader takes), then runs the targets one at a
# time at low priority for SECONDS each (default 180). Findings go to build/fuzz/findings, each
# target's whole output to build/fuzz/KIND.log; the executions and the last coverage line
# (cov: edges, ft: features) are printed.
#   cmake --preset fuzz && cmake --build --preset fuzz -j 2 && sh tests/fuzz/run.sh [SECONDS] [KIND...]
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$root/build/fuzz
seconds=${1:-180}
[ $# -gt 0 ] && shift
kinds=${*:-nrrd nifti metaimage off obj ply stl vtk vtp}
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
  for d in regressions seeds; do
    if [ -d "$root/tests/fuzz/$d/$kind" ]; then cp "$root/tests/fuzz/$d/$kind"/* "$corpus/"; fi
  done
  echo "== fuzz_$kind: $(ls "$corpus" | wc -l) seeds, ${seconds}s"
  log=$build/$kind.log
  nice -n 19 "$build/tests/fuzz/fuzz_$kind" -max_total_time="$seconds" -max_len=16384 \
    -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$build/findings/$kind-" "$corpus" >"$log" 2>&1 || true
  grep -E 'stat::number_of_executed_units|ERROR|SUMMARY|Test unit written' "$log" || true
  grep -E '^#[0-9]+[[:space:]].*cov:' "$log" | tail -n 1
done
rm -rf "${TMPDIR:-/tmp}"/refine-fuzz-*
