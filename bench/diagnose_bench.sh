#!/usr/bin/env bash
# Benchmark of the discrepancy workflow: `diaphragm diagnose` on the shipped example, nine
# frequencies (0.1 ... 10 Hz) with every candidate effect. Target: under 30 s on 2 cores.
#   bash bench/diagnose_bench.sh [BUILD_DIR] [RUNS]      (default: build, 3 runs)
# Reports the whole command's wall time (minimum and median over the runs) and the split the program prints on
# stderr: simulation (runs without derivatives), gradients (runs with CVODES forward sensitivities) and
# optimisation (Ipopt itself), from the median run.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
runs="${2:-3}"
bin="$build/bin/diaphragm"
[ -x "$bin" ] || { echo "diagnose_bench: $bin not found; build first (cmake --build $build --target diaphragm)" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

walls=()
for ((i = 0; i < runs; ++i)); do
  t0=$(date +%s.%N)
  "$bin" diagnose --params "$here/examples/table6_params.json" --data "$here/examples/diagnose" \
    --out "$out/run$i" >"$out/out$i" 2>"$out/err$i"
  t1=$(date +%s.%N)
  walls+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.3f", b - a}') $i")
done
sorted="$(printf '%s\n' "${walls[@]}" | sort -g)"
median_run="$(echo "$sorted" | awk '{v[NR]=$2} END {print v[int((NR+1)/2)]}')"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "dataset: examples/diagnose, $(grep -c '^\[\[experiment\]\]' "$here/examples/diagnose/dataset.toml") experiments; $(sed -n 's/^diagnose: .* experiments, \([0-9]*\) samples.*/\1/p' "$out/err$median_run") samples"
echo "verdict: $(sed -n 's/^  missing effect: //p' "$out/out$median_run")"
echo "whole command: $(echo "$sorted" | awk '{v[NR]=$1} END {m = (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2; printf "min %.1f s, median %.1f s", v[1], m}')   [target < 30 s]"
echo "split (median run): $(sed -n 's/^time: //p' "$out/err$median_run")"
grep -E '^  candidate|^    gap|^  \(' "$out/err$median_run" | sed 's/^/  /'
