#!/usr/bin/env bash
# Benchmark of the lumped dynamic model: the paper's nine-frequency sweep (Table 6, ks from the example
# parameter file), as `diaphragm dynamics` runs it. Target: under 2 s on 2 cores.
#   bash bench/dynamics_bench.sh [BUILD_DIR] [RUNS]      (default: build, 10 runs)
# Reports the sweep's own wall time (printed by the program on stderr) and the whole process (start-up,
# linear analysis, and with --out the CSV/PNG/SVG files), minimum and median over the runs.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
runs="${2:-10}"
bin="$build/bin/diaphragm"
[ -x "$bin" ] || { echo "dynamics_bench: $bin not found; build first (cmake --build $build --target diaphragm)" >&2; exit 2; }
params="$here/examples/table6_params.json"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

stats() {  # min and median of the numbers on stdin
  sort -g | awk '{v[NR]=$1} END {m = (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2; printf "min %.3f s, median %.3f s", v[1], m}'
}

sweep=() whole=() files=()
for ((i = 0; i < runs; ++i)); do
  t0=$(date +%s.%N)
  "$bin" dynamics --params "$params" >/dev/null 2>"$out/err"
  t1=$(date +%s.%N)
  "$bin" dynamics --params "$params" --quiet --out "$out/run" >/dev/null
  t2=$(date +%s.%N)
  sweep+=("$(sed -n 's/^sweep: 9 frequencies in \([0-9.]*\) s.*/\1/p' "$out/err")")
  whole+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.4f", b - a}')")
  files+=("$(awk -v a="$t1" -v b="$t2" 'BEGIN {printf "%.4f", b - a}')")
done
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "integrator: $(grep '^sweep:' "$out/err" | sed 's/.*(\(.*\))/\1/')"
echo "nine-frequency sweep (in-process):        $(printf '%s\n' "${sweep[@]}" | stats)   [target < 2 s]"
echo "whole command, no files:                  $(printf '%s\n' "${whole[@]}" | stats)"
echo "whole command with --out (CSV, PNG, SVG): $(printf '%s\n' "${files[@]}" | stats)"
