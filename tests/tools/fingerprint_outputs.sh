#!/bin/sh
# Prints the SHA-256 of refine-mesh's outputs on four fixed cases (the paper protocol, remeshing
# with adaptive sizing, a threshold start, the biased torus), so that a refactor can show its
# outputs are byte-identical to the code before it:
#   sh tests/tools/fingerprint_outputs.sh BUILD_DIR WORK_DIR
set -eu
build=$1
work=$2
mkdir -p "$work"
cd "$work"
phantom=$build/make-phantom
refine="$build/refine-mesh --quiet --threads 2"
"$phantom" -o sphere.nrrd --mesh sphere.off --psf 1 --noise 5 --seed 7 >/dev/null
"$phantom" -o torus.nrrd --mesh torus.off --shape torus --major 25 --minor 9 --tilt 20 \
  --psf 1 --bias 0.2 --noise 3 --seed 3 >/dev/null
run() {
  name=$1
  shift
  set +e
  $refine "$@" -o "out-$name.off" --report "out-$name.json"
  echo "$name exit $?"
  set -e
}
run paper sphere.nrrd sphere.off --quality 0.8
run adaptive sphere.nrrd sphere.off --quality 0.9 --max-deviation 0.1
run threshold sphere.nrrd --init-threshold 50 --quality 0.85
run torus torus.nrrd torus.off --quality 0.8
# Sequences whose edge swaps start from the mesh as read (no swap has renumbered its edges).
run steps-ed-s sphere.nrrd sphere.off --steps ED,S,S,ED,ST,ED
run steps-es sphere.nrrd sphere.off --steps ED,ES,S,S,ED
run steps-rm sphere.nrrd sphere.off --steps RM,ED,ST,ED --edge-length 2.5
sha256sum out-*.off
