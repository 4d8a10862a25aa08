#!/usr/bin/env bash
# The paper's readings side by side on its shipped scenes: each SCENES file under four readings
# of its contact law:
#   soy       the shipped file: [materials] name = "soybean" (Boac et al. 2010: e 0.6,
#             mu 0.45 / 0.30, mu_r 0.05, Table 1's stiffnesses), the paper scenes' default;
#   soy_norr  the same without rolling resistance (rolling_friction = 0);
#   gamma     name = "paper_table1": Table 1's friction, its damping read as gamma in 1/s
#             (e ~ 0.99), no rolling resistance;
#   literal   Table 1 with its damping read as eta in N s/m, integrated with
#             verlet_implicit_dashpot (from the gamma reading's settled fill).
# Prints one row per run: reading, scene, beans out, mean flow (kg/s), the mean normal pressure
# on the hopper walls (Pa), the first arch (s) and how the run ended. Runs JOBS at a time, one
# thread each. DURATION: seconds after the gate opens (default: each file's own; a varied
# discharge stops once the silo is empty). DT=spread runs at dt = "auto" with
# auto_accuracy = "spread" (the largest dt whose errors stay inside the seed-to-seed spread,
# README "Time step"); DT=paper at each file's own dt. HELD: stop a run once an arch has held
# this many seconds (0: never).
# Usage: bash benches/readings.sh
#   env: SCENES="discharge_varied_a30 discharge_varied_a45 discharge_varied_a60"
#        READINGS="soy soy_norr gamma literal" DURATION= DT=paper HELD=10 JOBS=2
#        OUT=/tmp/siloflow-readings BIN=(a built siloflow; default: build this tree's)
set -euo pipefail
cd "$(dirname "$0")/.."
SCENES=${SCENES:-discharge_varied_a30 discharge_varied_a45 discharge_varied_a60}
READINGS=${READINGS:-soy soy_norr gamma literal}
DURATION=${DURATION:-}; DT=${DT:-paper}; HELD=${HELD:-10}; JOBS=${JOBS:-2}
OUT=${OUT:-/tmp/siloflow-readings}
if [ -z "${BIN:-}" ]; then cargo build --release --quiet; fi
bin=${BIN:-$PWD/target/release/siloflow}
mkdir -p "$OUT"
for scene in $SCENES; do
  python3 - "scenarios/$scene.toml" "$OUT" "$scene" "$DT" "$HELD" "$READINGS" <<'PY'
import re, sys
src, out, scene, dt, held, readings = sys.argv[1:7]
s = open(src).read()
mat = re.compile(r"\[materials\][^\n]*\n(?:.*\n)*?(?=\n\[|\Z)")
assert mat.search(s), f"{src}: no [materials] section"
if dt == "spread":
    s = re.sub(r"dt_s = [^\n]*", 'dt_s = "auto"\nauto_accuracy = "spread"', s, count=1)
if float(held) > 0:
    s = s.replace("[view]", f"[arch]\nstop_when_held_s = {held}\n\n[view]", 1) if "[view]" in s \
        else s + f"\n[arch]\nstop_when_held_s = {held}\n"
s = s.replace("force_network = true", "force_network = false")
def material(text):
    return mat.sub(text, s, count=1)
files = {
    "soy": s,
    "soy_norr": material('[materials]\nname = "soybean"\n\n[materials.particle_particle]\n'
                         'rolling_friction = 0.0\n\n[materials.particle_wall]\nrolling_friction = 0.0\n'),
    "gamma": material('[materials]\nname = "paper_table1"\n'),
    # The same settled fill as the gamma reading (the settling damping replaces both dampings
    # while t < 0), then the literal dashpot from t = 0.
    "literal": material(
        '[materials]\nname = "paper_table1"\n\n[materials.particle_particle]\n'
        'damping = { eta_n_s_per_m = 130.48 }\n\n[materials.particle_wall]\n'
        'damping = { eta_n_s_per_m = 139.62 }\n').replace(
        'integrator = "velocity_verlet"', 'integrator = "verlet_implicit_dashpot"'),
}
for r in readings.split():
    open(f"{out}/{r}__{scene}.toml", "w").write(files[r])
PY
done
dur=${DURATION:+--duration $DURATION}
for scene in $SCENES; do for r in $READINGS; do echo "$OUT/${r}__$scene.toml"; done; done |
  xargs -P "$JOBS" -I{} sh -c \
  "$bin run {} --threads 1 $dur --out {}.rrd > {}.log 2>&1 || echo 'FAILED {}'"
python3 - "$OUT" "$SCENES" "$READINGS" <<'PY'
import json, os, sys
out, scenes, readings = sys.argv[1], sys.argv[2].split(), sys.argv[3].split()
print(f"{'reading':9} {'scene':24} {'t (s)':>6} {'out':>5} {'kg/s':>7} {'hopper Pa':>9} {'arch (s)':>8}  end")
for scene in scenes:
    for r in readings:
        f = os.path.join(out, f"{r}__{scene}.toml.summary.json")
        if not os.path.exists(f):
            print(f"{r:9} {scene:24} (no summary)")
            continue
        d = json.load(open(f))
        hop = [s["mean_normal_pressure_pa"] for s in d["wall_segments"] if s["wall"].endswith("hopper")]
        p = sum(hop) / len(hop) if hop else float("nan")
        arch = d["arch_events"][0]["t_formed"] if d["arch_events"] else None
        flow = d["mean_flow_rate_kg_s"] or float("nan")
        print(f"{r:9} {scene:24} {d['sim_time_s']:6.1f} {d['discharged']:5} {flow:7.4f} {p:9.0f} "
              f"{arch if arch is None else round(arch, 2)!s:>8}  {d['stop_reason'] or d['status']}")
PY
