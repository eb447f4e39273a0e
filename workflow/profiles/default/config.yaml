# Local execution: snakemake --workflow-profile workflow/profiles/default (Snakemake only
# looks for profiles/default next to the Snakefile by itself).
cores: 2
printshellcmds: true
rerun-incomplete: true
show-failed-logs: true
latency-wait: 5
