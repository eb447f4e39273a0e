# Local execution (picked up automatically as the workflow profile).
cores: 2
printshellcmds: true
rerun-incomplete: true
show-failed-logs: true
latency-wait: 5
