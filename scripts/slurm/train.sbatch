#!/bin/bash
# A long training run that survives preemption and time limits: Slurm signals
# the batch shell 120 s before the limit (--signal=B:TERM@120); the shell passes
# SIGTERM to rbpsim, which finishes its step, writes checkpoint.pt and exits;
# the job then requeues itself. On preemption or `scontrol requeue`, slurmd
# sends SIGTERM to rbpsim directly. Either way the requeued job runs the same
# command line, and `rbpsim train` resumes from the checkpoint in OUT
# bit-exactly; a run that already finished exits at once.
#
#   sbatch scripts/slurm/train.sbatch OUT [train options]
#   e.g. sbatch scripts/slurm/train.sbatch runs/s1 --suite scenes/train.yaml \
#          --preset cpu --stage 1 --iters 4500
#
# What a requeue costs: the steps since the last checkpoint are redone only
# when rbpsim was killed without SIGTERM (node failure): keep --checkpoint-every
# small enough for that; after SIGTERM nothing is redone but the job's start
# (loading the suite, priors and checkpoint, a few seconds).
#SBATCH --job-name=rbpsim-train
#SBATCH --cpus-per-task=2
#SBATCH --time=24:00:00
#SBATCH --signal=B:TERM@120
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=rbpsim-train-%j.out
set -uo pipefail
if [ $# -lt 1 ]; then
  echo "usage: sbatch $0 OUT [train options]" >&2
  exit 2
fi
out=$1
shift
export OMP_WAIT_POLICY=PASSIVE
echo "rbpsim-train: job ${SLURM_JOB_ID:-?} restart ${SLURM_RESTART_COUNT:-0} on $(hostname)"
"${RBPSIM:-rbpsim}" --threads "${SLURM_CPUS_PER_TASK:-1}" train "$@" --out "$out" &
pid=$!
on_term() {
  kill -TERM "$pid" 2>/dev/null
  wait "$pid"
  # Near the time limit the job must requeue itself; after a requeue or a
  # preemption Slurm already did, and this fails harmlessly.
  [ -n "${SLURM_JOB_ID:-}" ] && scontrol requeue "$SLURM_JOB_ID" 2>/dev/null
  exit 0
}
trap on_term TERM
wait "$pid"
status=$?
exit "$status"
