# Snakemake profile for a Slurm cluster through plain sbatch (`--profile apps/workflow/profiles/slurm`).
# It works with Debian's Snakemake 7.21, whose own `--slurm` executor needs Slurm accounting
# (slurmdbd) and fails on a cluster without it. Jobs ask for the rule's threads as CPUs, its
# mem_mb and runtime (minutes); Snakemake waits up to 10 s for outputs to appear on the
# shared file system. Site options (partition, account) go into the sbatch line.
cluster: "sbatch --parsable -c {threads} --mem={resources.mem_mb} --time={resources.runtime} --job-name=smk-{rule} --output=.snakemake/slurm-%j.log"
cluster-cancel: scancel
latency-wait: 10
jobs: 100
max-jobs-per-second: 10
# For rules that declare neither; the workflow's cluster rules declare both.
default-resources:
  - mem_mb=1000
  - runtime=30
