#!/usr/bin/env bash
# Slurm end to end: a sweep of 4 short points submitted with `siloflow sweep --slurm --wait`
# as a job array to a one-node Slurm started here (munged, slurmctld, slurmd, with a
# generated config), collected and checked (4 rows, every status completed); then a second
# submission finds nothing left to run. Prints the job id, the tasks' states and the table,
# and stops exactly the daemons it started (by pid).
#
# Needs root (it installs slurm-wlm and munge with apt where they are missing, writes the
# munge key and runs the daemons). Skips, with exit 0, only where apt cannot install them.
# SILOFLOW_BIN: the binary to test (default: built here with `cargo build --release`).
set -euo pipefail
cd "$(dirname "$0")/../.."
say() { echo "slurm test: $*"; }

if [[ -n "${SILOFLOW_BIN:-}" ]]; then
  BIN=$SILOFLOW_BIN
else
  cargo build --release --quiet
  BIN=${CARGO_TARGET_DIR:-$PWD/target}/release/siloflow
fi
BIN=$(realpath "$BIN")
export PATH="$PATH:/usr/sbin:/sbin"

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  say "installing slurm-wlm and munge with apt"
  if [[ $(id -u) -ne 0 ]] || ! (export DEBIAN_FRONTEND=noninteractive
      apt-get update -qq && apt-get install -y -qq slurm-wlm munge >/dev/null); then
    say "SKIPPED: apt cannot install slurm-wlm and munge here (needs root and a Debian mirror)"
    exit 0
  fi
fi

WORK=$(mktemp -d /tmp/siloflow-slurm.XXXXXX)
STARTED=()
stop_daemons() {
  local i pid
  # In the reverse order of their start: slurmd, slurmctld, munged.
  for ((i = ${#STARTED[@]} - 1; i >= 0; i--)); do
    pid=${STARTED[i]}
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  say "stopped the daemons started here (pids ${STARTED[*]:-none})"
}
trap stop_daemons EXIT
fail() {
  say "FAILED: $*; the files are in $WORK"
  for f in "$WORK"/*.log "$WORK"/*.out; do [[ -f $f ]] && { echo "--- $f"; tail -n 20 "$f"; }; done
  exit 1
}

# munge: a key, its folders owned by munge, munged in the foreground (so its pid is ours).
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  say "munged already runs here; using it"
else
  mkdir -p /etc/munge /var/log/munge /run/munge /var/lib/munge
  if [[ ! -s /etc/munge/munge.key ]]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  chown -R munge:munge /etc/munge /var/log/munge /run/munge /var/lib/munge
  chmod 700 /etc/munge /var/log/munge /var/lib/munge
  chmod 755 /run/munge
  chmod 400 /etc/munge/munge.key
  setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged --foreground --force \
    >"$WORK/munged.log" 2>&1 &
  STARTED+=($!)
  for _ in $(seq 1 50); do
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
    sleep 0.2
  done
  munge -n | unmunge >/dev/null 2>&1 || fail "munged did not start"
  say "munged started (pid ${STARTED[-1]})"
fi

# A one-node cluster of this machine, its own ports, state and logs in $WORK.
HOST=$(hostname -s)
export SLURM_CONF=$WORK/slurm.conf
mkdir -p "$WORK/state" "$WORK/spool"
cat >"$SLURM_CONF" <<EOF
ClusterName=siloflowtest
SlurmctldHost=$HOST
SlurmctldPort=6917
SlurmdPort=6918
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MinJobAge=600
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
NodeName=$HOST CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -f "$SLURM_CONF" >"$WORK/slurmctld.out" 2>&1 &
STARTED+=($!)
sleep 1
slurmd -D -f "$SLURM_CONF" >"$WORK/slurmd.out" 2>&1 &
STARTED+=($!)
say "slurmctld (pid ${STARTED[-2]}) and slurmd (pid ${STARTED[-1]}) started, config $SLURM_CONF"
for _ in $(seq 1 60); do
  state=$(sinfo -h -n "$HOST" -o %T 2>/dev/null || true)
  [[ $state == idle ]] && break
  sleep 0.5
done
[[ ${state:-} == idle ]] || fail "the node is not idle (sinfo says '${state:-nothing}')"
sinfo

# The sweep: a 40-bean silo, 4 points (2 outlets x 2 seeds) of 0.2 s each.
cat >"$WORK/tiny.toml" <<'EOF'
name = "tiny"
[time]
dt_s = 5.2711e-6
duration_s = 0.2
[silo]
width_m = 0.1
height_m = 0.2
hopper_angle_deg = 45
outlet_width_m = 0.04
[particles]
density_kg_m3 = 1033
seed = 1
classes = [{ diameter_m = 0.006, count = 20 }, { diameter_m = 0.0075, count = 20 }]
[particles.fill]
method = "lattice"
settle_s = 0.01
[materials.particle_particle]
damping = { restitution = 0.5 }
[materials.particle_wall]
damping = { restitution = 0.5 }
EOF
cat >"$WORK/slurm4.toml" <<'EOF'
name = "slurm4"
scenario = "tiny.toml"
[axes]
"silo.outlet_width_m" = [0.04, 0.05]
"particles.seed" = [1, 2]
EOF
OUT=$WORK/out
"$BIN" sweep "$WORK/slurm4.toml" --out "$OUT" --slurm --wait --poll-s 1 >"$WORK/submit.txt" \
  2> >(tee "$WORK/submit.err" >&2) || fail "siloflow sweep --slurm --wait failed"
JOB=$(head -n 1 "$WORK/submit.txt")
[[ $JOB =~ ^[0-9]+$ ]] || fail "no job id from sbatch --parsable (got '$JOB')"
grep -q -- "--array=0-3" "$OUT/slurm4/sweep.sbatch" || fail "the job script has no --array=0-3"
say "job id: $JOB"
say "task states (slurm, point):"
tail -n +2 "$WORK/submit.txt"
[[ $(grep -c COMPLETED "$WORK/submit.txt") -eq 4 ]] || fail "not every task COMPLETED"

"$BIN" collect "$OUT/slurm4" --out "$WORK/table.csv" --out "$WORK/table.parquet"
rows=$(($(wc -l <"$WORK/table.csv") - 1))
[[ $rows -eq 4 ]] || fail "the table has $rows rows, not 4"
col=$(head -n 1 "$WORK/table.csv" | tr ',' '\n' | grep -nx status | cut -d: -f1)
[[ -n $col ]] || fail "the table has no status column"
completed=$(tail -n +2 "$WORK/table.csv" | cut -d, -f"$col" | grep -cx completed || true)
[[ $completed -eq 4 ]] || fail "$completed of 4 points completed"
[[ -s $WORK/table.parquet ]] || fail "no Parquet table"
say "the table ($WORK/table.csv):"
if command -v column >/dev/null; then column -t -s, "$WORK/table.csv"; else cat "$WORK/table.csv"; fi

# Resubmitting a finished sweep submits nothing.
"$BIN" sweep "$WORK/slurm4.toml" --out "$OUT" --slurm 2>"$WORK/resubmit.err" >/dev/null
grep -q "nothing to submit" "$WORK/resubmit.err" || fail "a second submission ran points again"
say "a second submission submits nothing: $(cat "$WORK/resubmit.err")"

# A cancelled task (what a time limit does too): the run stops on SIGTERM and its point is
# left interrupted, not done, so the next submission runs it again.
cat >"$WORK/cancel1.toml" <<'EOF'
name = "cancel1"
scenario = "tiny.toml"
[set]
"time.duration_s" = 120
"discharge.mode" = "closed"
EOF
CJOB=$("$BIN" sweep "$WORK/cancel1.toml" --out "$OUT" --slurm 2>/dev/null)
PT=$OUT/cancel1/point-0000
for _ in $(seq 1 100); do grep -q "particles, dt" "$PT/log.txt" 2>/dev/null && break; sleep 0.2; done
grep -q "particles, dt" "$PT/log.txt" || fail "the task of job $CJOB did not start its run"
scancel "$CJOB"
for _ in $(seq 1 150); do [[ -z $(squeue -h -j "$CJOB" 2>/dev/null) ]] && break; sleep 0.2; done
grep -q '"state": "interrupted"' "$PT/status.json" || fail "the cancelled point is not marked interrupted"
[[ ! -e $PT/summary.json ]] || fail "the cancelled point kept a summary"
say "job $CJOB cancelled: $(scontrol -o show job "$CJOB" | grep -o 'JobState=[A-Z]*'); the point: $(grep -o '"message": "[^"]*"' "$PT/status.json")"
"$BIN" sweep "$WORK/cancel1.toml" --out "$OUT" --slurm --dry-run 2>/dev/null | grep -q -- "--array=0$" ||
  fail "the cancelled point would not be submitted again"
say "PASSED"
rm -rf "$WORK"
