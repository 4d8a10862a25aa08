#!/usr/bin/env bash
# The paper's readings side by side on its varied discharge (30, 45, 60 degrees; 7,500 beans,
# 0.06 m outlet): each shipped scenarios/discharge_varied_aNN.toml under four readings of its
# contact law, the first DURATION seconds of discharge after its cached settle:
#   gamma     the shipped file: Table 1's damping read as gamma in 1/s (e ~ 0.99);
#   literal   Table 1's damping read as eta in N s/m, integrated with verlet_implicit_dashpot
#             (settled with those contacts: no settle_damping);
#   soy       [materials] name = "soybean" (Boac et al. 2010: e 0.6, mu 0.45 / 0.30, mu_r 0.05);
#   soy_norr  the same without rolling resistance (rolling_friction = 0).
# Prints one row per run: reading, angle, beans out, mean flow (kg/s) and the mean normal
# pressure on the hopper walls (Pa). Runs JOBS at a time, one thread each.
# Usage: bash benches/readings.sh   (env: DURATION=2 JOBS=2 OUT=/tmp/siloflow-readings)
set -euo pipefail
cd "$(dirname "$0")/.."
DURATION=${DURATION:-2}; JOBS=${JOBS:-2}; OUT=${OUT:-/tmp/siloflow-readings}
cargo build --release --quiet
bin=$PWD/target/release/siloflow
mkdir -p "$OUT"
for a in 30 45 60; do
  src=scenarios/discharge_varied_a$a.toml
  cp "$src" "$OUT/gamma_a$a.toml"
  python3 - "$src" "$OUT" "$a" <<'PY'
import re, sys
src, out, a = sys.argv[1], sys.argv[2], sys.argv[3]
s = open(src).read()
lit = s.replace('integrator = "velocity_verlet"', 'integrator = "verlet_implicit_dashpot"')
# The literal contacts settle the fill themselves (over-damped): switching from the settling
# damping to them at t = 0 trips the energy guard under the implicit dashpot (an open defect).
lit = "\n".join(l for l in lit.splitlines() if not l.startswith("settle_damping")) + "\n"
lit = lit.replace("damping = { gamma_per_s = 130.48 }", "damping = { eta_n_s_per_m = 130.48 }")
lit = lit.replace("damping = { gamma_per_s = 139.62 }", "damping = { eta_n_s_per_m = 139.62 }")
open(f"{out}/literal_a{a}.toml", "w").write(lit)
# The named material gives every contact key: the file's own contact sections are dropped.
head = s[: s.index("[materials.particle_particle]")]
soy = head + '[materials]\nname = "soybean"\n\n[output]\nframe_rate_hz = 10\n'
open(f"{out}/soy_a{a}.toml", "w").write(soy)
norr = soy + "\n[materials.particle_particle]\nrolling_friction = 0.0\n\n[materials.particle_wall]\nrolling_friction = 0.0\n"
open(f"{out}/soy_norr_a{a}.toml", "w").write(norr)
PY
done
ls "$OUT"/*.toml | xargs -P "$JOBS" -I{} sh -c \
  "$bin run {} --threads 1 --duration $DURATION --out {}.rrd > {}.log 2>&1 || echo 'FAILED {}'"
python3 - "$OUT" <<'PY'
import glob, json, os, sys
print("reading   angle  beans out  flow (kg/s)  hopper pressure (Pa)  status")
for f in sorted(glob.glob(os.path.join(sys.argv[1], "*.toml.summary.json"))):
    d = json.load(open(f))
    name = os.path.basename(f).split(".toml")[0]
    reading, a = name.rsplit("_a", 1)
    hop = [s["mean_normal_pressure_pa"] for s in d["wall_segments"] if s["wall"].endswith("hopper")]
    p = sum(hop) / len(hop) if hop else float("nan")
    print(f"{reading:9} {a:>5}  {d['discharged']:9}  {d['mean_flow_rate_kg_s'] or float('nan'):11.4f}  {p:20.0f}  {d['status']}")
PY
