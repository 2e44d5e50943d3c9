#!/usr/bin/env bash
# The Snakemake workflow over three phantoms on a real Slurm through the shipped profile
# (run inside single_node_slurm.sh): three meshes, three reports, the batch QC index, and
# every refine job submitted with sbatch.
#   workflow_through_sbatch.sh WORK_DIR REFINE_MESH MAKE_PHANTOM WORKFLOW_DIR
set -euo pipefail
work="$1" refine_mesh="$2" make_phantom="$3" workflow="$4"
if ! command -v snakemake >/dev/null; then
  echo "SKIPPED: snakemake is not installed (.ci/build.sh test installs it)"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work/scans"
cd "$work"
for i in 1 2 3; do
  "$make_phantom" -o scans/sub-0$i.nrrd --mesh scans/sub-0$i.ply --radius $((9 + i)) --seed $i \
    --size 60 60 60 >/dev/null
done
submitted_before=$(grep -c _slurm_rpc_submit_batch_job "$SLURM_LOG" || true)
snakemake -s "$workflow/Snakefile" --profile "$workflow/profiles/slurm" -q \
  --config scans="$work/scans" out="$work/derivatives" refine_mesh="$refine_mesh" mem_mb=1000
out="$work/derivatives/refine-mesh"
status=0
for i in 1 2 3; do
  for f in "sub-0${i}_desc-refined_mesh.vtk" "sub-0${i}_desc-refined_report.json" \
           "qc/sub-0$i/index.html"; do
    [[ -s "$out/$f" ]] || { echo "missing: $out/$f"; status=1; }
  done
done
rows=$(grep -c '<tr class="' "$out/qc/index.html" || true)
[[ "$rows" == 3 ]] || { echo "the batch index has $rows rows, not 3"; status=1; }
submitted=$(( $(grep -c _slurm_rpc_submit_batch_job "$SLURM_LOG" || true) - submitted_before ))
# Three refine jobs and the index; the bookkeeping rules are local.
[[ "$submitted" == 4 ]] || { echo "$submitted jobs went through sbatch, not 4"; status=1; }
echo "workflow on Slurm: $submitted sbatch jobs, batch index with $rows rows"
exit $status
