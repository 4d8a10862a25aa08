"""Plots work-precision.csv (from `siloflow bench work-precision`) as work-precision.png:
relative error against run time, one panel per case, one line per integrator."""
import csv
import math
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

src = sys.argv[1] if len(sys.argv) > 1 else "work-precision.csv"
dst = sys.argv[2] if len(sys.argv) > 2 else "work-precision.png"
rows = list(csv.DictReader(open(src)))
cases = sorted({r["case"] for r in rows})
fig, axes = plt.subplots(1, len(cases), figsize=(4.2 * len(cases), 4), squeeze=False)
for ax, case in zip(axes[0], cases):
    lines = defaultdict(list)
    for r in rows:
        if r["case"] == case:
            err = float(r["rel_error"])
            if math.isfinite(err) and err > 0:
                lines[r["integrator"]].append((float(r["steps_per_tc"]), err))
    for name, pts in sorted(lines.items()):
        pts.sort()
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label=name)
    ax.set_title(case, fontsize=8)
    ax.set_xlabel("t_c / dt (run time grows with it)")
    ax.set_ylabel("relative error")
    ax.grid(True, which="both", alpha=0.3)
axes[0][0].legend(fontsize=7)
fig.tight_layout()
fig.savefig(dst, dpi=110)
print("wrote", dst)
