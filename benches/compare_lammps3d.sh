#!/usr/bin/env bash
# Side-by-side speed on the 3-D reference hopper scene: LAMMPS (../shared/peers/lammps3d/
# run_lammps3d.sh, 20,000 spheres settled in a cylinder over a 45-degree cone, on 1 and 2 MPI
# ranks) and siloflow (scenarios/bench_reference3d.toml, the same scene and physics, on 1 and 2
# threads), the same number of discharge steps, in one go on the same machine. Prints both
# particle-steps/s figures, the ratio, and how many beans each had below the outlet plane
# (z < 0, the removed ones included) at the end.
#
# The repetitions are interleaved as in compare_lammps.sh: round r runs siloflow on 1 and 2
# threads, then LAMMPS on 1 and 2 ranks, and prints the ratio of its best siloflow to its best
# LAMMPS; at the end, the best of all rounds against the best of all.
# Usage: bash benches/compare_lammps3d.sh   (env: REPS=1, STEPS=20000, SKIP_LAMMPS=0, SKIP_PREP=1)
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${REPS:-1}
STEPS=${STEPS:-20000}
peer=../shared/peers/lammps3d/run_lammps3d.sh
scn=scenarios/bench_reference3d.toml
cargo build --release --quiet
bin=target/release/siloflow
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# STEPS steps of the scene's dt after the gate opens.
dur=$(python3 -c "print($STEPS * 5.2711e-6)")
# Settle (and cache) the fill once, so the timed runs start from the settled state.
$bin run $scn --duration 0 --threads 2 --out "$out/warm.rrd" >/dev/null 2>&1
# Beans below the outlet plane in a saved state (z < 0) and those removed 0.1 m below it.
below() {
  python3 - "$1" "$2" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); p = s["world"]["particles"]
n = sum(1 for x, r in zip(p["pos"], p["remove"]) if x[2] < 0 and not r)
d = json.load(open(sys.argv[2]))["discharged"]
print(f"{n + d} below the outlet ({d} removed)")
PY
}
best_sf=0
best_l=0
prep=${SKIP_PREP:-1}
for r in $(seq 1 "$REPS"); do
  round_sf=0
  for t in 1 2; do
    $bin run $scn --threads $t --duration "$dur" --out "$out/t$t.rrd" --save-state "$out/t$t.state.json" >/dev/null 2>&1
    ps=$(python3 -c "import json;print(json.load(open('$out/t$t.summary.json'))['particle_steps_per_s'])")
    printf 'siloflow  %d thread(s), rep %d: %.4g particle-steps/s, %s after %d steps\n' \
      "$t" "$r" "$ps" "$(below "$out/t$t.state.json" "$out/t$t.summary.json")" "$STEPS"
    round_sf=$(python3 -c "print(max($round_sf, $ps))")
  done
  best_sf=$(python3 -c "print(max($best_sf, $round_sf))")
  if [ "${SKIP_LAMMPS:-0}" = 1 ]; then continue; fi
  log=$out/lammps.$r.log
  # The settled LAMMPS state is prepared where there is none (SKIP_PREP=0: anew) and reused.
  REPS=1 NRUN=$STEPS SKIP_PREP=$prep bash "$peer" | tee "$log"
  prep=1
  round_l=$(grep -o 'particle-steps/s = [0-9.e+]*' "$log" | awk '{print $3}' | sort -g | tail -1)
  best_l=$(python3 -c "print(max($best_l, $round_l))")
  python3 -c "print(f'round $r: best siloflow {$round_sf:.4g}, best LAMMPS {$round_l:.4g}: ratio {$round_sf/$round_l:.2f}x')"
done
if [ "${SKIP_LAMMPS:-0}" = 1 ]; then exit 0; fi
python3 -c "print(f'best siloflow {$best_sf:.4g} particle-steps/s, best LAMMPS {$best_l:.4g}: ratio {$best_sf/$best_l:.2f}x (goal 10x)')"
