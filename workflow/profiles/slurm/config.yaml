# Slurm execution through snakemake-executor-plugin-slurm 2.8.0 (pip extra `slurm`):
#
#   snakemake --profile workflow/profiles/slurm [--configfile config/ci.yaml]
#
# Run it on the login node (not inside a job): Snakemake submits every job with
#   sbatch -t <runtime> --mem <mem_mb> --cpus-per-task=<threads> [-A ...] [-p ...]
# from the resources each rule declares, and polls Slurm for their states.
# See README, "Running on a Slurm cluster". Tested on a one-node Slurm 22.05
# by tests/test_slurm.py (tests/slurm/start-cluster.sh).
executor: slurm
# Jobs in the queue at once (pending or running); Slurm does the packing.
jobs: 50
# Shared file systems (NFS, Lustre) can show a job's outputs late on the login node.
latency-wait: 30
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true

# Fallbacks for a rule that declares no resources (every netfem rule declares
# threads, mem_mb and runtime in minutes).
default-resources:
  runtime: 30
  mem_mb: 1000
  # Most clusters need an account and many a partition: set yours here
  # (applies to every job) ...
  # slurm_account: "myaccount"
  # slurm_partition: "compute"

# ... and override per rule, e.g. the multiscale runs on another partition with
# more time and memory (keys: runtime [min], mem_mb, slurm_partition,
# slurm_account, constraint, qos, slurm_extra for any other sbatch option):
# set-resources:
#   run_case:
#     slurm_partition: "long"
#     runtime: 720
#     mem_mb: 16000
#     slurm_extra: "'--mail-type=FAIL'"
# Threads: set `run: {threads: N}` in the study config, not `set-threads`: the
# config value is both the job's --cpus-per-task and what `netfem run` gives
# numba (set-threads would change the allocation only).

# Job status polling. The plugin defaults to `sacct`, which needs slurmdbd
# (job accounting); without it sacct fails and the plugin waits forever after
# the jobs finish. `squeue` works everywhere as long as Slurm's MinJobAge
# (`scontrol show config | grep MinJobAge`, default 300 s) outlasts the poll
# interval (which backs off to at most 180 s) and is >= 3 x the initial wait
# below; otherwise the plugin falls back to sacct. On a cluster with job
# accounting you may delete this line.
slurm-status-command: squeue
# Poll interval (plugin 2.8.0): seconds-between-status-checks at first; after a
# poll that sees a job finish, slurm-init-seconds-before-status-checks; each poll
# that sees none adds 10 s, up to 180 s. 10 s keeps short jobs moving without
# loading a shared slurmctld (the plugin's own default is 40 s).
slurm-init-seconds-before-status-checks: 10
seconds-between-status-checks: 10
