#!/usr/bin/env bash
# Beverloo in 3-D: runs sweeps/beverloo3d.toml (a flat-bottomed cylinder, 3,000 beans, five
# round outlets x two seeds) and fits the mean discharge rate W (kg/s) against the outlet
# diameter D to W = C rho_b sqrt(g) (D - k d)^n:
#   - n = 5/2 fixed: W^(2/5) is linear in D, its intercept gives k (in mean diameters d);
#   - n free, k from that fit;
#   - n free, k = 1.5 (a usual value for spheres);
#   - n and k both free (least squares of log W over a grid of k): with a few outlets only, a
#     flat valley along which n and k trade off.
# Outlets where every seed clogged (no steady rate) are listed and left out of the fits.
# rho_b = 0.6 x 1033 kg/m^3 (a random packing of the beans' density), stated, not measured.
# Usage: bash benches/beverloo3d.sh   (env: OUT=/tmp/siloflow-beverloo3d JOBS=2 BIN=)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-/tmp/siloflow-beverloo3d}; JOBS=${JOBS:-2}
if [ -z "${BIN:-}" ]; then cargo build --release --quiet; fi
bin=${BIN:-$PWD/target/release/siloflow}
"$bin" sweep sweeps/beverloo3d.toml --jobs "$JOBS" --threads 1 --out "$OUT"
"$bin" collect "$OUT/beverloo3d" --out "$OUT/beverloo3d/table.csv"
python3 - "$OUT/beverloo3d/table.csv" <<'PY'
import csv, math, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["status"] == "completed"]
d = (1400 * 0.006 + 1600 * 0.0075) / 3000            # mean diameter (m)
rho_b, g = 0.6 * 1033.0, 9.81
by, clogged = {}, {}
for r in rows:
    x = float(r["silo.outlet_diameter_m"])
    if r["mean_flow_rate_kg_s"] not in ("", "null"):
        by.setdefault(x, []).append(float(r["mean_flow_rate_kg_s"]))
    elif r.get("arch_count") not in ("", "0", None):
        clogged[x] = clogged.get(x, 0) + 1
for x in sorted(set(clogged) - set(by)):
    print(f"D = {x:.3f} m ({x / d:.2f} d): every seed clogged (a dome), no steady rate")
D = sorted(by)
W = [sum(by[x]) / len(by[x]) for x in D]
def line(xs, ys):
    n = len(xs); mx = sum(xs) / n; my = sum(ys) / n
    s = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    return s, my - s * mx
def log_fit(k):
    xs, ys = [math.log(x - k * d) for x in D], [math.log(w) for w in W]
    s, b = line(xs, ys)
    return s, sum((y - s * x - b) ** 2 for x, y in zip(xs, ys))
def free_n(k):
    return log_fit(k)[0]
print("D (m)   D/d   W (kg/s, mean of seeds)  seeds")
for x, w in zip(D, W):
    print(f"{x:.3f}  {x / d:4.2f}  {w:.4f}  " + " ".join(f"{v:.4f}" for v in by[x]))
y = [w ** 0.4 for w in W]
s, b = line(D, y)
k = -b / s / d
my = sum(y) / len(y)
r2 = 1 - sum((v - s * x - b) ** 2 for x, v in zip(D, y)) / sum((v - my) ** 2 for v in y)
C = s ** 2.5 / (rho_b * math.sqrt(g))
print(f"n = 5/2 fixed: W^(2/5) linear in D with R^2 = {r2:.4f}; k = {k:.2f} d, C = {C:.3f} (rho_b = {rho_b:.0f} kg/m^3 assumed)")
print(f"n free, k = {k:.2f}: n = {free_n(k):.2f}")
print(f"n free, k = 1.5: n = {free_n(1.5):.2f}")
ks = [i / 100 for i in range(0, 300) if min(D) - i / 100 * d > 0]
best = min(ks, key=lambda kk: log_fit(kk)[1])
near = [kk for kk in ks if log_fit(kk)[1] < 2 * log_fit(best)[1]]
print(f"n and k free: k = {best:.2f} d, n = {free_n(best):.2f}; within twice its residual "
      f"k = {min(near):.2f}-{max(near):.2f} d, n = {free_n(max(near)):.2f}-{free_n(min(near)):.2f}")
print("2-D for comparison (validation.md): n = 3/2 expected")
PY
