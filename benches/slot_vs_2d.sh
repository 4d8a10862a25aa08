#!/usr/bin/env bash
# The slot silo (scenarios/slot_silo.toml, 3-D) against its 2-D twin (slot_silo_2d.toml): for
# each seed, both discharges to the end on one thread, and the settled fill's pressures (the
# last 0.05 s of settling, gate closed). Prints, per run: the steady flow rate (beans/s and
# kg/s, the summary's least-squares slope) and the same per metre of depth (the 3-D run's over
# its depth, the 2-D run's over its slice thickness, the mix's mean diameter), the mean hopper
# pressure while discharging (the first 0.3 s) and settled, and the front and back walls' mean
# normal and shear pressure (3-D). docs/slot_vs_2d.md holds a table of its output.
# Usage: bash benches/slot_vs_2d.sh [BIN] [SEEDS...]   (default target/release/siloflow, 1 2 3)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/siloflow}
shift || true
seeds=${*:-1 2 3}
out=$(mktemp -d)
for seed in $seeds; do
  for f in slot_silo slot_silo_2d; do
    sed "s/^seed = 1/seed = $seed/" "scenarios/$f.toml" > "$out/$f.toml"
    sed 's/^average_from_s = 0.0/average_from_s = -0.05/; s/^average_to_s = 0.3/average_to_s = 0.0/' \
      "$out/$f.toml" > "$out/${f}_settled.toml"
    "$bin" run "$out/$f.toml" --threads 1 --no-cache --out "$out/$f.rrd" >/dev/null 2>&1
    "$bin" run "$out/${f}_settled.toml" --threads 1 --no-cache --duration 0 \
      --out "$out/${f}_settled.rrd" >/dev/null 2>&1
  done
  python3 - "$out" "$seed" <<'PY'
import json, sys
out, seed = sys.argv[1], sys.argv[2]
def mean(s, walls, key):
    v = [x[key] for x in s["wall_segments"] if x["wall"] in walls and x[key] != 0.0]
    return sum(v) / len(v) if v else float("nan")
for name, dim in (("slot_silo", "3-D"), ("slot_silo_2d", "2-D")):
    s = json.load(open(f"{out}/{name}.summary.json"))
    st = json.load(open(f"{out}/{name}_settled.summary.json"))
    depth = 0.027 if dim == "3-D" else s["pressure_thickness_m"]
    n, kg = s["mean_flow_rate_particles_s"], s["mean_flow_rate_kg_s"]
    fb = ("front", "back")
    print(f"seed {seed} {dim}: {n:7.1f} beans/s {kg:.4f} kg/s | per m of depth {n/depth:7.0f} beans/s "
          f"{kg/depth:5.2f} kg/s | hopper {s['bottom_wall_mean_normal_pressure_pa']:5.1f} Pa discharging, "
          f"{st['bottom_wall_mean_normal_pressure_pa']:5.1f} Pa settled | front/back normal "
          f"{mean(s, fb, 'mean_normal_pressure_pa'):5.1f} Pa shear {mean(s, fb, 'mean_shear_pressure_pa'):5.1f} Pa "
          f"| {s['discharged']} of {s['particles_initial']} out by {s['sim_time_s']:.2f} s")
PY
done
rm -rf "$out"
