# cluster.inc — a one-node SLURM cluster on this host, everything under one directory
# (sourced by tests/slurm/test_slurm.sh and scripts/bench_slurm.sh, not run).
#   cluster_start DIR   munged, slurmctld, slurmd with their key, sockets, state, spool,
#                       logs and pid files under DIR; exports SLURM_CONF; returns non-zero
#                       with a message on stderr if this host cannot run them
#   cluster_stop        cancels every job left in this private cluster, stops the daemons
#                       by pid (also done by a watchdog if the calling shell dies first)
# A requeued job waits cred_expire seconds before it starts again (120 by default; 10 here).
# No cgroup plugins (proctrack/linuxproc, task/none), so it runs in a plain container as root.

cluster_pids=()   # daemons started, in start order
cluster_watchdog=

cluster_log() { echo "[$(date -u +%H:%M:%S)] $*"; }

free_port() { # a TCP port nobody listens on
  /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# wait_for SECONDS COMMAND...: poll COMMAND every 0.2 s until it succeeds (gives up early
# when the process cluster_owner, if set, is gone)
wait_for() {
  local limit=$(( $1 * 5 )) i=0; shift
  until "$@" >/dev/null 2>&1; do
    i=$((i + 1)); [ $i -ge $limit ] && return 1
    [ -n "${cluster_owner:-}" ] && ! kill -0 "$cluster_owner" 2>/dev/null && return 1
    sleep 0.2
  done
}

cluster_start() {
  local d=$1 node cpus port_ctl port_d
  if [ "$(id -u)" -ne 0 ]; then
    echo "cannot run a SLURM cluster here: slurmd needs root (uid $(id -u))" >&2; return 1
  fi
  for b in munged mungekey slurmctld slurmd sbatch squeue scontrol scancel srun; do
    command -v "$b" >/dev/null || { echo "cannot run a SLURM cluster here: $b missing" >&2; return 1; }
  done
  node=$(hostname -s)
  cpus=$(nproc)
  mkdir -p "$d/munge" "$d/state" "$d/spool" "$d/log" "$d/run" "$d/tmp"
  chmod 711 "$d/munge"   # the socket lives here: others need x, the key stays 0600

  mungekey --create --keyfile="$d/munge/munge.key" || return 1
  munged --force --socket="$d/munge/munge.socket" --key-file="$d/munge/munge.key" \
         --pid-file="$d/munge/munged.pid" --log-file="$d/log/munged.log" --seed-file="$d/munge/munged.seed" \
         --foreground 2>> "$d/log/munged.stderr" &
  cluster_pids+=($!)
  if ! wait_for 10 test -S "$d/munge/munge.socket"; then
    echo "cannot run a SLURM cluster here: munged did not start ($(tail -3 "$d/log/munged.log" "$d/log/munged.stderr" 2>/dev/null))" >&2
    return 1
  fi

  port_ctl=$(free_port); port_d=$(free_port)
  while [ "$port_d" = "$port_ctl" ]; do port_d=$(free_port); done
  cat > "$d/slurm.conf" <<CONF
ClusterName=gearsweep-test
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$port_ctl
SlurmdPort=$port_d
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$d/munge/munge.socket,cred_expire=10
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/run/slurmctld.pid
SlurmdPidFile=$d/run/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
TmpFS=$d/tmp
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
PlugStackConfig=$d/plugstack.conf
MailProg=/bin/true
ReturnToService=2
KillWait=2
MinJobAge=600
SchedulerParameters=sched_interval=1
SlurmdDebug=info
SlurmctldDebug=info
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=100 State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
  : > "$d/plugstack.conf"
  export SLURM_CONF=$d/slurm.conf

  slurmctld -D -i -f "$SLURM_CONF" 2>> "$d/log/slurmctld.stderr" &
  cluster_pids+=($!)
  if ! wait_for 20 scontrol ping; then
    echo "cannot run a SLURM cluster here: slurmctld did not answer ($(tail -5 "$d/log/slurmctld.log" "$d/log/slurmctld.stderr" 2>/dev/null))" >&2
    return 1
  fi
  slurmd -D -f "$SLURM_CONF" 2>> "$d/log/slurmd.stderr" &
  cluster_pids+=($!)
  if ! wait_for 30 node_idle "$node"; then
    echo "cannot run a SLURM cluster here: slurmd did not register its node ($(tail -5 "$d/log/slurmd.log" "$d/log/slurmd.stderr" 2>/dev/null))" >&2
    return 1
  fi
  start_watchdog
  cluster_log "cluster up: node $node ($cpus CPUs), slurmctld port $port_ctl, slurmd port $port_d, munged/slurmctld/slurmd pids ${cluster_pids[*]}"
}

node_idle() { sinfo -h -n "$1" -o %T | grep -qx idle; }

# A process that outlives a shell killed before it could stop the cluster (SIGKILL, or a
# crash of bash itself), then stops it and what the shell ran against it; it keeps
# SLURM_CONF out of its own children.
start_watchdog() {
  local owner=$$ conf=$SLURM_CONF
  (
    trap '' INT TERM HUP
    unset SLURM_CONF
    while kill -0 "$owner" 2>/dev/null; do sleep 1; done
    export SLURM_CONF=$conf
    cluster_stop
    # and what the dead shell ran against the cluster (it all carries SLURM_CONF)
    pids=$(leftover_processes "$(dirname "$conf")")
    [ -n "$pids" ] && kill -TERM $pids
  ) < /dev/null > /dev/null 2>&1 &
  cluster_watchdog=$!
}

cluster_stop() {
  local pid i jobs
  if [ -n "$cluster_watchdog" ] && [ "$BASHPID" = $$ ]; then
    kill -KILL "$cluster_watchdog" 2>/dev/null; wait "$cluster_watchdog" 2>/dev/null
    cluster_watchdog=
  fi
  if [ ${#cluster_pids[@]} -gt 0 ] && [ -n "${SLURM_CONF:-}" ]; then
    # every job of this private cluster is ours
    jobs=$(squeue -h -o %A 2>/dev/null | sort -u)
    [ -n "$jobs" ] && { scancel $jobs 2>/dev/null; wait_for 30 no_jobs_left; }
  fi
  # daemons in reverse order: slurmd, slurmctld, munged
  for ((i = ${#cluster_pids[@]} - 1; i >= 0; i--)); do
    pid=${cluster_pids[i]}
    kill -TERM "$pid" 2>/dev/null || continue
    wait_for 15 not_running "$pid" || kill -KILL "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
  done
  cluster_pids=()
}

not_running() { ! kill -0 "$1" 2>/dev/null; }
no_jobs_left() { [ -z "$(squeue -h -o %i 2>/dev/null)" ]; }

# leftover_processes DIR: pids of processes that still carry this cluster's SLURM_CONF
# (slurmstepd, job scripts and what they started inherit it)
leftover_processes() {
  local f pid
  for f in /proc/[0-9]*/environ; do
    pid=${f#/proc/}; pid=${pid%/environ}
    [ "$pid" = $$ ] || [ "$pid" = "$BASHPID" ] && continue
    while IFS= read -r -d '' var; do
      [ "$var" = "SLURM_CONF=$1/slurm.conf" ] && { echo "$pid"; break; }
    done 2>/dev/null < "$f"
  done
}
