# Slurm execution through snakemake-executor-plugin-slurm (pip extra `slurm`):
#   snakemake --profile workflow/profiles/slurm
# Every rule declares threads, mem_mb and runtime; the plugin turns them into
# `sbatch --cpus-per-task --mem -t`. Set your account/partition here or per rule
# (see README, "Running on a Slurm cluster").
executor: slurm
jobs: 50
latency-wait: 30
rerun-incomplete: true
printshellcmds: true
default-resources:
  runtime: 30
  mem_mb: 1000
  # slurm_account: "myaccount"
  # slurm_partition: "compute"
# Without slurmdbd, `sacct` is unavailable; poll with squeue instead.
slurm-status-command: squeue
