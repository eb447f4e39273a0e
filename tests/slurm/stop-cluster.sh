#!/usr/bin/env bash
# Stop the one-node test cluster of tests/slurm/start-cluster.sh: slurmd,
# slurmctld and munged, each by the PID in its PID file, then remove the PID
# files (a stale root-owned /run/slurmctld.pid breaks the next start and the
# package's removal script). Leaves packages, configuration and state in place.
# Idempotent: a daemon that is not running is skipped.
set -uo pipefail

log() { printf '[stop-cluster] %s\n' "$*" >&2; }
[ "$(id -u)" -eq 0 ] || { log "must be run as root"; exit 2; }

status=0
stop() { # name pidfile
  local name=$1 pidfile=$2 pid
  if [ -s "$pidfile" ] && pid=$(cat "$pidfile") && kill -0 "$pid" 2>/dev/null; then
    log "stopping $name (pid $pid)"
    kill -TERM "$pid"
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
      log "$name (pid $pid) ignored SIGTERM for 10 s; sending SIGKILL"
      kill -KILL "$pid" 2>/dev/null || true
      sleep 0.2
      kill -0 "$pid" 2>/dev/null && { log "$name (pid $pid) is still running"; status=1; }
    fi
  fi
  rm -f "$pidfile"
}

# slurmd first (it reports to slurmctld), munged last (both authenticate through it).
stop slurmd /run/slurmd.pid
stop slurmctld /run/slurmctld.pid
stop munged /run/munge/munged.pid
exit $status
