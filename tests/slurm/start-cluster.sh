#!/usr/bin/env bash
# Start a real one-node Slurm cluster on this machine (Debian's slurmctld,
# slurmd and munge) for tests/test_slurm.py (run with `pytest --slurm` or
# NETFEM_TEST_SLURM=1), or for trying the Slurm profile:
#
#   sudo bash tests/slurm/start-cluster.sh     # idempotent; ~10 s from clean
#   sudo bash tests/slurm/stop-cluster.sh
#
# What it does, each step only when needed:
#   - installs slurm-wlm and munge with apt-get (--no-install-recommends);
#   - writes /etc/slurm/slurm.conf from tests/slurm/slurm.conf.in: this host,
#     its CPUs/memory from `slurmd -C`, NodeAddr 127.0.0.1, one partition;
#   - starts munged, slurmctld and slurmd (no systemd here: package scripts
#     start nothing) and waits until `sinfo` reports the node idle.
#
# Exit status: 0 the cluster is up; 2 Slurm cannot be started here (not root,
# no apt-get, a slurm.conf this script did not write) -- a test skips;
# 1 an attempt failed (install, daemon start, node never idle) -- a test fails.
set -uo pipefail

HERE=$(cd "$(dirname "$0")" && pwd)
TEMPLATE=$HERE/slurm.conf.in
CONF=/etc/slurm/slurm.conf
STATE=/var/lib/netfem-slurm            # state, spool, logs, job completion log
MARKER=netfem-test-cluster
WAIT_SECONDS=${NETFEM_SLURM_WAIT:-60}

log() { printf '[start-cluster] %s\n' "$*" >&2; }
cannot() { log "cannot start Slurm here: $*"; exit 2; }
fail() { log "FAILED: $*"; exit 1; }

alive() { # pidfile -> true if it names a live process
  [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null
}

show_logs() {
  for f in "$STATE/slurmctld.log" "$STATE/slurmd.log" /var/log/munge/munged.log; do
    [ -f "$f" ] && { log "--- last lines of $f"; tail -n 15 "$f" >&2; }
  done
}

node_state() { # compact state of our node as sinfo reports it (idle, mix, drain, ...)
  sinfo --noheader --nodes="$NODENAME" --format=%t 2>/dev/null | head -n1 | tr -d '*~#!%$@^-'
}

# --- a cluster that is already up needs nothing (also the non-root case) ------
if [ -f "$CONF" ] && grep -q "$MARKER" "$CONF" && command -v sinfo >/dev/null; then
  NODENAME=$(sed -n 's/^NodeName=\([^ ]*\).*/\1/p' "$CONF" | head -n1)
  if [ "$(id -u)" -ne 0 ]; then
    case "$(node_state)" in
      idle|mix|alloc) log "cluster already up (node $NODENAME $(node_state))"; exit 0 ;;
    esac
  fi
fi

[ "$(id -u)" -eq 0 ] || cannot "not root (installing packages and starting slurmctld/slurmd need root)"

# --- packages -----------------------------------------------------------------
missing=()
command -v munged >/dev/null || missing+=(munge)
for exe in slurmctld slurmd sinfo sbatch squeue; do
  command -v "$exe" >/dev/null || { missing+=(slurm-wlm); break; }
done
if [ ${#missing[@]} -gt 0 ]; then
  command -v apt-get >/dev/null || cannot "Slurm/munge are missing and there is no apt-get to install them"
  log "installing slurm-wlm munge (apt-get --no-install-recommends)"
  export DEBIAN_FRONTEND=noninteractive
  if ! apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null 2>&1; then
    apt-get update -qq >/dev/null 2>&1 || fail "apt-get update failed"
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null \
      || fail "apt-get install slurm-wlm munge failed"
  fi
fi
for exe in munged munge unmunge slurmctld slurmd sinfo sbatch squeue scontrol; do
  command -v "$exe" >/dev/null || fail "$exe not found after installing slurm-wlm and munge"
done
id slurm >/dev/null 2>&1 || fail "the slurm user does not exist (the slurm-wlm package creates it)"
id munge >/dev/null 2>&1 || fail "the munge user does not exist (the munge package creates it)"

# --- slurm.conf -----------------------------------------------------------------
# `slurmd -C` prints this host's NodeName/CPUs/Boards/Sockets/Cores/Threads/RealMemory.
NODE=$(slurmd -C 2>/dev/null | head -n1)
case "$NODE" in NodeName=*) ;; *) fail "slurmd -C did not print a node line: '$NODE'" ;; esac
NODENAME=$(printf '%s' "$NODE" | sed 's/^NodeName=\([^ ]*\).*/\1/')
HOST=$(hostname -s)
[ "$HOST" = "$NODENAME" ] || fail "hostname -s ($HOST) differs from slurmd's node name ($NODENAME)"

mkdir -p /etc/slurm "$STATE/slurmctld" "$STATE/slurmd"
chown slurm:slurm "$STATE" "$STATE/slurmctld"
chmod 0755 "$STATE"
new=$(mktemp)
sed -e "s|@HOST@|$HOST|g" -e "s|@NODE@|$NODE|g" -e "s|@NODENAME@|$NODENAME|g" \
    -e "s|@STATE@|$STATE|g" "$TEMPLATE" > "$new"
changed=0
if [ -f "$CONF" ] && ! grep -q "$MARKER" "$CONF"; then
  rm -f "$new"
  cannot "$CONF exists and was not written by this script; refusing to overwrite a real cluster's configuration"
fi
if ! cmp -s "$new" "$CONF"; then
  install -m 0644 "$new" "$CONF"
  changed=1
  log "wrote $CONF (node: $NODE)"
fi
rm -f "$new"

# --- munge ------------------------------------------------------------------------
if ! (munge -n | unmunge) >/dev/null 2>&1; then
  if [ ! -s /etc/munge/munge.key ]; then
    log "creating /etc/munge/munge.key"
    mungekey --create --keyfile=/etc/munge/munge.key || fail "mungekey --create failed"
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
  fi
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  chmod 0755 /run/munge
  alive /run/munge/munged.pid || rm -f /run/munge/munged.pid /run/munge/munge.socket.2*
  log "starting munged"
  runuser -u munge -- /usr/sbin/munged || { show_logs; fail "munged did not start"; }
  for _ in $(seq 50); do (munge -n | unmunge) >/dev/null 2>&1 && break; sleep 0.1; done
  (munge -n | unmunge) >/dev/null 2>&1 || { show_logs; fail "munge credentials do not round-trip"; }
fi

# --- slurmctld and slurmd --------------------------------------------------------------
stop_daemon() { # name pidfile
  if alive "$2"; then
    local pid; pid=$(cat "$2")
    log "stopping $1 (pid $pid) to apply the new configuration"
    kill "$pid"
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  fi
  rm -f "$2"
}
if [ "$changed" -eq 1 ]; then
  stop_daemon slurmd /run/slurmd.pid
  stop_daemon slurmctld /run/slurmctld.pid
fi

if ! alive /run/slurmctld.pid; then
  rm -f /run/slurmctld.pid          # stale (root-owned) PID file from a killed daemon
  log "starting slurmctld"
  slurmctld || { show_logs; fail "slurmctld did not start"; }
fi
for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q 'is UP' && break; sleep 0.1; done
scontrol ping 2>/dev/null | grep -q 'is UP' || { show_logs; fail "slurmctld does not answer 'scontrol ping'"; }

if ! alive /run/slurmd.pid; then
  rm -f /run/slurmd.pid
  log "starting slurmd"
  slurmd || { show_logs; fail "slurmd did not start"; }
fi

# --- wait for the node ----------------------------------------------------------------------
resumed=0
for _ in $(seq $((WAIT_SECONDS * 5))); do
  state=$(node_state)
  case "$state" in
    idle|mix|alloc)
      log "cluster up: node $NODENAME $state ($(sinfo --noheader --format='%P %c CPUs %m MB' | head -n1))"
      exit 0 ;;
    drain|drng|down|fail)
      # e.g. left drained by an earlier run's unclean stop
      if [ "$resumed" -eq 0 ]; then
        log "node $NODENAME is $state; resuming it"
        scontrol update NodeName="$NODENAME" State=RESUME || true
        resumed=1
      fi ;;
  esac
  sleep 0.2
done
show_logs
sinfo -N -l >&2 || true
fail "node $NODENAME did not become idle within ${WAIT_SECONDS} s (last state: '${state:-none}')"
