#!/usr/bin/env bash
# Benchmark of the coupled amplifier on the shipped example: the full run (response sweeps, map, critical
# curves, initial volume, the coupled FE check, files and plots) and the rerun that reuses its responses
# (--reuse). Prints each run's wall time, the median of N, and the peak memory (/usr/bin/time). Not a test:
# quote the figures with the machine noted.
#   bash bench/amplifier_bench.sh [N]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh >/dev/null
n=${1:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"
bin=build/bin/diaphragm
"$bin" amplifier examples/hfam.toml --out "$out/first" -q >/dev/null
# name, then the command's arguments: N timed runs, each wall time and the median.
timed() {
  local name=$1 k
  shift
  for k in $(seq "$n"); do
    /usr/bin/time -f '%e %M' -o "$out/t" "$bin" "$@" >/dev/null
    cat "$out/t"
  done | sort -n | awk -v name="$name" '{ w[NR] = $1; m = $2 > m ? $2 : m }
    END { printf "%s: median %.2f s wall of %d (%.2f..%.2f), peak %.0f MiB\n", name, w[int((NR + 1) / 2)], NR, w[1], w[NR], m / 1024 }'
}
timed "full run" amplifier examples/hfam.toml --out "$out/full" -q
n=$((n * 3)) timed "--reuse" amplifier examples/hfam.toml --out "$out/again" -q --reuse "$out/first"
