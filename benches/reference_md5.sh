#!/usr/bin/env bash
# The reference scene's saved state after its 20,000 discharge steps, per thread count and
# kernel: every line must show the same md5 (the engine gives bitwise the same run on any
# number of threads and with the generic kernel). The settled fill is cached in
# recordings/cache on the first run (the md5 is that of a run started from the cache).
# Usage: bash benches/reference_md5.sh [BIN]   (default target/release/siloflow)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/siloflow}
out=$(mktemp -d)
"$bin" run scenarios/bench_reference.toml --duration 0 --out "$out/settle.rrd" >/dev/null 2>&1
cfgs=("1" "2" "3" "2 off")
# The eight-lane path where the CPU has AVX-512 (elsewhere it would run the four-lane one).
grep -q avx512dq /proc/cpuinfo 2>/dev/null && cfgs+=("2 avx512")
for cfg in "${cfgs[@]}"; do
  set -- $cfg
  t=$1
  simd=${2:-}
  SILOFLOW_SIMD=$simd "$bin" run scenarios/bench_reference.toml --threads "$t" \
    --save-state "$out/state.json" --out "$out/ref.rrd" >/dev/null 2>&1
  rate=$(python3 -c "import json,sys; print('%.3e' % json.load(open(sys.argv[1]))['particle_steps_per_s'])" "$out/ref.summary.json")
  echo "threads $t${simd:+ SILOFLOW_SIMD=$simd}: md5 $(md5sum < "$out/state.json" | cut -c1-32)  $rate particle-steps/s"
done
rm -rf "$out"
