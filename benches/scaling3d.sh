#!/usr/bin/env bash
# Cost against size on the 3-D engine: particle-steps/s of the 3-D reference scene's physics
# (scenarios/bench_reference3d.toml: the paper's 6 / 7.5 mm mix, gran/hooke/history, dt
# 5.2711e-6 s, 45-degree cone) at about 10k, 40k and 160k beans, and the ratio of each figure to
# that of the smallest (1.00 = linear cost; the goal is within 20 %, 0.8-1.2).
#
# Each scene is the reference silo scaled by (N / 20,000)^(1/3) (cylinder and outlet diameters),
# so the bed keeps its shape; its lattice fill settles for SETTLE s under strong damping with the
# gate closed (cached in $DIR/cache on the first run), then STEPS discharge steps are timed from
# the settled fill. Scenes and recordings go to $DIR.
# Usage: bash benches/scaling3d.sh   (env: SIZES="10000 40000 160000" STEPS=2000 SETTLE=0.05
#                                       THREADS=1 REPS=1 DIR=/tmp/siloflow-scaling3d)
set -euo pipefail
cd "$(dirname "$0")/.."
SIZES=${SIZES:-"10000 40000 160000"}
STEPS=${STEPS:-2000}
SETTLE=${SETTLE:-0.05}
THREADS=${THREADS:-1}
REPS=${REPS:-1}
DIR=${DIR:-/tmp/siloflow-scaling3d}
mkdir -p "$DIR/cache"
cargo build --release --quiet
bin=$PWD/target/release/siloflow
dur=$(python3 -c "print($STEPS * 5.2711e-6)")
for n in $SIZES; do
  python3 - "$n" "$SETTLE" > "$DIR/scale$n.toml" <<'PY'
import math, sys
n, settle = int(sys.argv[1]), float(sys.argv[2])
s = (n / 20000) ** (1 / 3)
d, d0 = 0.2 * s, 0.05 * s
hop = 0.5 * (d - d0)                      # 45-degree cone
# An HCP lattice of spacing 1.04 x 7.5 mm holds sqrt(2) / a^3 sites per m^3.
a = 1.04 * 0.0075
col = n / (math.sqrt(2) / a ** 3 * math.pi * (d / 2 - a) ** 2)
h = hop + 1.5 * col + 0.05
small = round(n * 3500 / 7500)
print(f"""name = "scale{n}"
description = "bench_reference3d scaled to {n} beans (benches/scaling3d.sh)"
dimension = 3
[time]
dt_s = 5.2711e-6
duration_s = 0.01
integrator = "velocity_verlet"
[silo]
diameter_m = {d:.5f}
height_m = {h:.4f}
hopper_angle_deg = 45
outlet_diameter_m = {d0:.5f}
removal_depth_m = 0.1
[particles]
density_kg_m3 = 1033
mass_model = "sphere"
seed = 12345
classes = [ {{ diameter_m = 0.006, count = {small} }}, {{ diameter_m = 0.0075, count = {n - small} }} ]
[particles.fill]
method = "lattice"
settle_s = {settle}
settle_damping = {{ restitution = 0.1 }}
[materials.particle_particle]
kn_n_per_m = 2.8322e4
ks_n_per_m = 2.5740e4
mu = 0.33
damping = {{ gamma_per_s = 8250 }}
[materials.particle_wall]
kn_n_per_m = 2.8322e4
ks_n_per_m = 2.5740e4
mu = 0.33
damping = {{ gamma_per_s = 5463 }}
[neighbour]
skin_m = 0.0018
[output]
frame_rate_hz = 30""")
PY
  # Settle and cache the fill (not timed).
  $bin run "$DIR/scale$n.toml" --duration 0 --threads 2 --cache-dir "$DIR/cache" --out "$DIR/warm$n.rrd" >/dev/null 2>&1
done
results=""
for r in $(seq 1 "$REPS"); do
  for n in $SIZES; do
    $bin run "$DIR/scale$n.toml" --duration "$dur" --threads "$THREADS" --cache-dir "$DIR/cache" \
      --out "$DIR/run$n.rrd" >/dev/null 2>&1
    ps=$(python3 -c "import json;print(json.load(open('$DIR/run$n.summary.json'))['particle_steps_per_s'])")
    printf 'round %d, %6d beans, %d thread(s), %d steps: %.4g particle-steps/s\n' "$r" "$n" "$THREADS" "$STEPS" "$ps"
    results="$results $n:$ps"
  done
done
python3 - $results <<'PY'
import sys, statistics
by = {}
for a in sys.argv[1:]:
    n, ps = a.split(":"); by.setdefault(int(n), []).append(float(ps))
n0 = min(by)
base = statistics.median(by[n0])
print("beans    particle-steps/s (median)   ratio to linear")
for n in sorted(by):
    m = statistics.median(by[n])
    print(f"{n:>6}   {m:.4g}                   {m / base:.2f}")
PY
