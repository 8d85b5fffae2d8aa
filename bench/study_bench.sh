#!/usr/bin/env bash
# Benchmark of design studies: `diaphragm study examples/study_rd_size.toml` (27 rolling diaphragms, full
# factorial) with 1 and with 2 jobs at once, from a fresh folder each time. Target: under 60 s with 2 jobs on
# this 2-core machine. Prints the wall time of each, the designs per minute and the speed-up.
#   bash bench/study_bench.sh [BUILD_DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
bin="$build/bin/diaphragm"
[ -x "$bin" ] || { echo "study_bench: $bin not found; build first" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
declare -A wall
for jobs in 1 2; do
  t0=$(date +%s.%N)
  "$bin" study "$here/examples/study_rd_size.toml" --out "$out/j$jobs" --jobs "$jobs" -q
  t1=$(date +%s.%N)
  wall[$jobs]=$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.1f", b - a}')
  n=$(($(wc -l < "$out/j$jobs/results.csv") - 1))
  ok=$(grep -c ',ok,' "$out/j$jobs/results.csv" || true)
  echo "jobs $jobs: $n designs ($ok ok) in ${wall[$jobs]} s: $(awk -v n="$n" -v w="${wall[$jobs]}" 'BEGIN {printf "%.1f", 60 * n / w}') designs per minute"
done
cmp -s "$out/j1/results.csv" "$out/j2/results.csv" && echo "results.csv identical with 1 and 2 jobs" || echo "results.csv DIFFERS between 1 and 2 jobs"
echo "speed-up 1 -> 2 jobs: $(awk -v a="${wall[1]}" -v b="${wall[2]}" 'BEGIN {printf "%.2f", a / b}')   [target: 2 jobs under 60 s]"
