#!/usr/bin/env bash
# Side-by-side speed on the reference hopper scene: LAMMPS (../shared/peers/lammps/run_lammps.sh,
# 20,000 discharge steps of 7,500 settled disks on 1 and 2 MPI ranks) and siloflow
# (scenarios/bench_reference.toml, the same scene and physics, on 1 and 2 threads), in one go on
# the same machine. Prints both particle-steps/s figures and the ratio.
#
# The repetitions are interleaved: round r runs siloflow on 1 and 2 threads, then LAMMPS on 1 and
# 2 ranks, so that both see the host as it is in those minutes (a shared host's speed drifts by
# tens of percent over a quarter of an hour). Each round prints its own ratio (its best siloflow
# against its best LAMMPS); then the best of all rounds against the best of all, and the median
# and range of the rounds' own ratios.
# Usage: bash benches/compare_lammps.sh      (env: REPS=1, SKIP_LAMMPS=0, SKIP_PREP=1)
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
best_l=0
ratios=""
prep=${SKIP_PREP:-1}
for r in $(seq 1 "$REPS"); do
  # What the host gives in these minutes (core-to-core latency, compute, cache and memory).
  $bin bench host
  round_sf=0
  for t in 1 2; do
    $bin run scenarios/bench_reference.toml --threads $t --out "$out/t$t.rrd" >/dev/null 2>&1
    ps=$(python3 -c "import json;print(json.load(open('$out/t$t.summary.json'))['particle_steps_per_s'])")
    out_n=$(python3 -c "import json;print(json.load(open('$out/t$t.summary.json'))['discharged'])")
    printf 'siloflow  %d thread(s), rep %d: %.4g particle-steps/s (%s discharged in 20,000 steps)\n' "$t" "$r" "$ps" "$out_n"
    round_sf=$(python3 -c "print(max($round_sf, $ps))")
  done
  best_sf=$(python3 -c "print(max($best_sf, $round_sf))")
  if [ "${SKIP_LAMMPS:-0}" = 1 ]; then continue; fi
  log=$out/lammps.$r.log
  # The settled LAMMPS state is prepared where there is none (SKIP_PREP=0: anew) and reused.
  REPS=1 SKIP_PREP=$prep bash "$peer" | tee "$log"
  prep=1
  round_l=$(grep -o 'particle-steps/s = [0-9.e+]*' "$log" | awk '{print $3}' | sort -g | tail -1)
  best_l=$(python3 -c "print(max($best_l, $round_l))")
  python3 -c "print(f'round $r: best siloflow {$round_sf:.4g}, best LAMMPS {$round_l:.4g}: ratio {$round_sf/$round_l:.2f}x')"
  ratios="$ratios $(python3 -c "print($round_sf/$round_l)")"
done
if [ "${SKIP_LAMMPS:-0}" = 1 ]; then exit 0; fi
python3 - "$best_sf" "$best_l" $ratios <<'PY'
import statistics, sys
sf, lm = float(sys.argv[1]), float(sys.argv[2])
print(f"best siloflow {sf:.4g} particle-steps/s, best LAMMPS {lm:.4g}: ratio {sf/lm:.2f}x (goal 10x)")
rounds = [float(x) for x in sys.argv[3:]]
# The rounds' own ratios (each round's programs saw the host in the same minutes).
print(f"rounds' ratios: median {statistics.median(rounds):.2f}x, lowest {min(rounds):.2f}x, highest {max(rounds):.2f}x")
PY
