#!/usr/bin/env bash
# A single-node Slurm cluster on this machine for the tests of `ale_scene sweep --executor slurm`:
# munged, slurmctld and slurmd on localhost, every file of theirs (key, sockets, state, spool,
# logs, slurm.conf) under DIR, on ports that were free at start, so it touches no system
# Slurm or munge and several can run side by side.
#
#   cluster.sh start DIR   start it; writes DIR/status: "up" or "unavailable: <why>", and
#                          DIR/etc/slurm.conf (clients use it through SLURM_CONF)
#   cluster.sh stop DIR    cancel its jobs, stop the three daemons (by their pid files)
#
# Needs root (slurmd starts jobs as their user; SlurmUser=root) and Debian's slurm-wlm and
# munge. Without them `start` records "unavailable" and exits 0, so the tests skip and say
# why; with CI=true or ALE_SLURM_REQUIRED=1 an unavailable cluster is an error (exit 1),
# since CI must really run them. ALE_SLURM_TESTS=off skips them on purpose.
set -uo pipefail

usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[[ $# -eq 2 ]] || usage
cmd=$1
DIR=$2
mkdir -p "$DIR" || exit 1
DIR=$(cd "$DIR" && pwd)
CONF=$DIR/etc/slurm.conf
required() { [[ "${CI:-}" == "true" || "${ALE_SLURM_REQUIRED:-0}" == "1" ]]; }

log() { echo "cluster.sh: $*" >&2; }

# Records why there is no cluster; an error only where the tests must run.
unavailable() {
  echo "unavailable: $*" >"$DIR/status"
  if required; then
    log "ERROR (CI=true / ALE_SLURM_REQUIRED=1): no Slurm cluster: $*"
    exit 1
  fi
  log "no Slurm cluster, the slurm tests will be skipped: $*"
  exit 0
}

pid_alive() { [[ -f "$1" ]] && kill -0 "$(cat "$1")" 2>/dev/null; }

stop_daemon() {  # pid file
  local f=$1 pid
  [[ -f "$f" ]] || return 0
  pid=$(cat "$f")
  if [[ -n "$pid" ]] && kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null
  fi
  rm -f "$f"
}

stop() {
  if [[ -f "$CONF" ]] && pid_alive "$DIR/run/slurmctld.pid"; then
    # Jobs first, so that no slurmstepd (and no ale_scene under it) outlives the cluster.
    SLURM_CONF=$CONF scancel --full --quiet --user="$(id -un)" 2>/dev/null
    for _ in $(seq 100); do
      [[ -z "$(SLURM_CONF=$CONF squeue -h -o %i 2>/dev/null)" ]] && break
      sleep 0.1
    done
  fi
  stop_daemon "$DIR/run/slurmd.pid"
  stop_daemon "$DIR/run/slurmctld.pid"
  stop_daemon "$DIR/run/munged.pid"
  if [[ -f "$DIR/run/munge_socket_dir" ]]; then
    rm -rf "$(cat "$DIR/run/munge_socket_dir")"
    rm -f "$DIR/run/munge_socket_dir"
  fi
}

# Two free TCP ports on the loopback interface (asked of the kernel, then released).
free_ports() {
  python3 - <<'EOF' 2>/dev/null || echo "$((20000 + RANDOM % 20000)) $((40000 + RANDOM % 20000))"
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(" ".join(str(s.getsockname()[1]) for s in socks))
EOF
}

start() {
  if [[ "${ALE_SLURM_TESTS:-on}" == "off" ]]; then
    echo "unavailable: ALE_SLURM_TESTS=off" >"$DIR/status"
    log "ALE_SLURM_TESTS=off: the slurm tests will be skipped"
    exit 0
  fi
  [[ "$(id -u)" -eq 0 ]] || unavailable "not root (slurmd must run as root; run the tests as root)"
  for b in munged mungekey slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
    command -v "$b" >/dev/null 2>&1 ||
      unavailable "'$b' not found (install Debian's slurm-wlm and munge: bash scripts/setup.sh)"
  done
  stop  # a cluster left over from an earlier start in DIR
  rm -rf "$DIR/etc" "$DIR/munge" "$DIR/state" "$DIR/spool" "$DIR/log" "$DIR/run"
  mkdir -p "$DIR/etc" "$DIR/munge" "$DIR/state" "$DIR/spool" "$DIR/log" "$DIR/run"
  chmod 0755 "$DIR" "$DIR/munge"
  echo "starting" >"$DIR/status"

  # munge: a fresh key; the socket path must fit a sockaddr_un (108 bytes).
  local sock=$DIR/munge/munge.socket
  if [[ ${#sock} -gt 100 ]]; then
    sock=$(mktemp -d /tmp/ale_munge.XXXXXX)/munge.socket
    chmod 0755 "$(dirname "$sock")"
    echo "$(dirname "$sock")" >"$DIR/run/munge_socket_dir"  # removed by stop
  fi
  mungekey --create --keyfile="$DIR/munge/munge.key" --force >/dev/null 2>&1 ||
    unavailable "mungekey could not create a key"
  chmod 0600 "$DIR/munge/munge.key"
  munged --force --key-file="$DIR/munge/munge.key" --socket="$sock" \
    --pid-file="$DIR/run/munged.pid" --log-file="$DIR/log/munged.log" \
    --seed-file="$DIR/munge/munged.seed" >"$DIR/log/munged.out" 2>&1 ||
    unavailable "munged did not start: $(tail -n 3 "$DIR/log/munged.out" "$DIR/log/munged.log" 2>/dev/null | tr '\n' ' ')"

  local host ports node
  host=$(hostname -s)
  read -r ctld_port slurmd_port <<<"$(free_ports)"
  # The node as slurmd sees it (CPUs, sockets, cores, memory), so that it is not drained.
  node=$(slurmd -C 2>/dev/null | head -n 1)
  [[ "$node" == NodeName=* ]] || unavailable "slurmd -C printed no node line"
  node=${node#NodeName=* }
  cat >"$CONF" <<EOF
# Written by tests/slurm/cluster.sh: a one-node test cluster, nothing of the system's.
ClusterName=ale_test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool/slurmd.%n
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
PlugStackConfig=$DIR/etc/plugstack.conf
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2,bf_interval=1
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
DefMemPerCPU=1000
ReturnToService=2
MinJobAge=600
KillWait=10
InactiveLimit=0
SlurmdTimeout=60
MaxArraySize=10001
NodeName=$host NodeAddr=127.0.0.1 $node State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  : >"$DIR/etc/plugstack.conf"
  export SLURM_CONF=$CONF
  slurmctld -f "$CONF" >"$DIR/log/slurmctld.out" 2>&1 ||
    unavailable "slurmctld did not start: $(tail -n 5 "$DIR/log/slurmctld.log" 2>/dev/null | tr '\n' ' ')"
  slurmd -f "$CONF" -N "$host" >"$DIR/log/slurmd.out" 2>&1 ||
    unavailable "slurmd did not start: $(tail -n 5 "$DIR/log/slurmd.log" 2>/dev/null | tr '\n' ' ')"
  # Up when the node is idle (not down, drained or unknown), within 30 s.
  local state=""
  for _ in $(seq 300); do
    state=$(sinfo -h -n "$host" -o %t 2>/dev/null | head -n 1)
    [[ "$state" == idle* || "$state" == mix* || "$state" == alloc* ]] && break
    sleep 0.1
  done
  if [[ "$state" != idle* && "$state" != mix* && "$state" != alloc* ]]; then
    local why
    why="node '$host' is '${state:-not reported}' after 30 s: $(tail -n 5 "$DIR/log/slurmctld.log" "$DIR/log/slurmd.log" 2>/dev/null | tr '\n' ' ')"
    stop
    unavailable "$why"
  fi
  echo "up" >"$DIR/status"
  log "up: SLURM_CONF=$CONF (node $host: $node; ports $ctld_port, $slurmd_port)"
}

case "$cmd" in
  start) start ;;
  stop) stop; log "stopped ($DIR)" ;;
  *) usage ;;
esac
