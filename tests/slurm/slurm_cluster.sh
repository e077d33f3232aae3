# Sourced by the Slurm tests: starts a single-node Slurm cluster (munged,
# slurmctld, slurmd) on 127.0.0.1 with its config, state, logs and sockets in
# $SLURM_TEST_DIR, and stops every daemon it started by its pid on exit, also
# when the test fails. Needs Debian's slurm-wlm and munge; returns 77 (CTest
# skip) when they are not installed.

slurm_test_have() {
  local b
  for b in munged slurmctld slurmd sbatch scontrol sinfo; do
    command -v "$b" >/dev/null 2>&1 || PATH="$PATH:/usr/sbin" command -v "$b" >/dev/null 2>&1 || return 1
  done
}

SLURM_TEST_PIDS=()
slurm_test_stop() {
  local pid
  # Daemons in reverse start order (slurmd, slurmctld, then munged, which they use).
  local i
  for ((i = ${#SLURM_TEST_PIDS[@]} - 1; i >= 0; --i)); do
    pid=${SLURM_TEST_PIDS[i]}
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  SLURM_TEST_PIDS=()
}

# A free TCP port on 127.0.0.1 (bind to port 0 and read the kernel's choice).
slurm_test_port() {
  local port
  for port in $(shuf -i 20000-60000 -n 20); do
    (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null || { echo "$port"; return; }
  done
  echo 0
}

slurm_test_start() {
  export PATH="$PATH:/usr/sbin"
  local dir=$SLURM_TEST_DIR
  mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
  chmod 700 "$dir/munge"
  head -c 1024 /dev/urandom > "$dir/munge/munge.key"
  chmod 400 "$dir/munge/munge.key"
  munged -F --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.sock" \
    --pid-file="$dir/munge/munged.pid" --seed-file="$dir/munge/munged.seed" \
    --log-file="$dir/munge/munged.log" > "$dir/munge/stdout.log" 2>&1 &
  SLURM_TEST_PIDS+=($!)
  for _ in $(seq 1 50); do [ -S "$dir/munge/munge.sock" ] && break; sleep 0.1; done
  [ -S "$dir/munge/munge.sock" ] || { echo "munged did not start:"; cat "$dir/munge/"*.log; return 1; }

  local node cpus
  node=$(hostname -s)
  cpus=$(nproc)
  export SLURM_CONF=$dir/slurm.conf
  cat > "$SLURM_CONF" <<CONF
ClusterName=rbpsimtest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$(slurm_test_port)
SlurmdPort=$(slurm_test_port)
CommunicationParameters=NoInAddrAny,NoCtldInAddrAny
SlurmUser=$(id -un)
AuthType=auth/munge
CredType=cred/munge
# cred_expire is also how long a requeued job waits before it may start again
# (default 120 s); the test requeues one.
AuthInfo=socket=$dir/munge/munge.sock,cred_expire=10
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
ReturnToService=2
MinJobAge=3600
KillWait=30
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
  slurmctld -D -c -f "$SLURM_CONF" > "$dir/slurmctld.stdout" 2>&1 &
  SLURM_TEST_PIDS+=($!)
  slurmd -D -f "$SLURM_CONF" -N "$node" > "$dir/slurmd.stdout" 2>&1 &
  SLURM_TEST_PIDS+=($!)
  local state=""
  for _ in $(seq 1 100); do
    state=$(sinfo -h -N -o %T 2>/dev/null | head -1)
    [ "$state" = idle ] && return 0
    sleep 0.2
  done
  echo "the node did not come up (state \"$state\"); logs:"
  tail -n 20 "$dir"/slurmctld.log "$dir"/slurmd.log "$dir"/*.stdout
  return 1
}

# Waits until job $1 (all its array tasks) left the queue; prints its final state.
slurm_test_wait() {
  local job=$1 timeout=${2:-300} state=""
  for _ in $(seq 1 $((timeout * 5))); do
    if [ -z "$(squeue -h -j "$job" -o %i 2>/dev/null)" ]; then break; fi
    sleep 0.2
  done
  scontrol show job "$job" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | sort | uniq -c | tr '\n' ' '
}
