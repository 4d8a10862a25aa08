#!/usr/bin/env bash
# Side-by-side speed on the reference hopper scene: LAMMPS (../shared/peers/lammps/run_lammps.sh,
# 20,000 discharge steps of 7,500 settled disks on 1 and 2 MPI ranks) and siloflow
# (scenarios/bench_reference.toml, the same scene and physics, on 1 and 2 threads), in one go on
# the same machine. Prints both particle-steps/s figures and the ratio.
# Usage: bash benches/compare_lammps.sh      (env: REPS=1, SKIP_LAMMPS=0)
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${REPS:-1}
peer=../shared/peers/lammps/run_lammps.sh
cargo build --release --quiet
bin=target/release/siloflow
out=$(mktemp -d)
# Settle (and cache) the fill once, so the timed runs start from the settled state.
$bin run scenarios/bench_reference.toml --duration 0 --out "$out/warm.rrd" >/dev/null 2>&1
best_sf=0
for t in 1 2; do
  for r in $(seq 1 "$REPS"); do
    $bin run scenarios/bench_reference.toml --threads $t --out "$out/t$t.rrd" >/dev/null 2>&1
    ps=$(python3 -c "import json;print(json.load(open('$out/t$t.summary.json'))['particle_steps_per_s'])")
    out_n=$(python3 -c "import json;print(json.load(open('$out/t$t.summary.json'))['discharged'])")
    printf 'siloflow  %d thread(s), rep %d: %.4g particle-steps/s (%s discharged in 20,000 steps)\n' "$t" "$r" "$ps" "$out_n"
    best_sf=$(python3 -c "print(max($best_sf, $ps))")
  done
done
if [ "${SKIP_LAMMPS:-0}" = 1 ]; then exit 0; fi
log=$out/lammps.log
REPS=$REPS bash "$peer" | tee "$log"
best_l=$(grep -o 'particle-steps/s = [0-9.e+]*' "$log" | awk '{print $3}' | sort -g | tail -1)
python3 - "$best_sf" "$best_l" <<'PY'
import sys
sf, lm = float(sys.argv[1]), float(sys.argv[2])
print(f"best siloflow {sf:.4g} particle-steps/s, best LAMMPS {lm:.4g}: ratio {sf/lm:.2f}x (goal 10x)")
PY
