#!/usr/bin/env bash
# A small study (the flat annulus, 3 x 2 material constants, two jobs bad input) run as a Slurm job array with
# its dependent merge job on a one-node Slurm started on localhost (scripts/slurm-localhost.sh), its merged
# files compared byte for byte with the same study run here. Skips (exit 77) where Slurm cannot be started:
# not root, no apt to install it, or daemons that do not come up.
#   bash tests/slurm/study_on_slurm.sh BINARY SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
[ "$(id -u)" = 0 ] || { echo "skip: starting a local Slurm needs root"; exit 77; }
work=$(mktemp -d)
export SLURM_LOCALHOST_RUN=$work/run
mkdir -p "$SLURM_LOCALHOST_RUN"
if ! bash "$src/scripts/slurm-localhost.sh" start "$work/conf" >"$work/start.log" 2>&1; then
  echo "skip: Slurm could not be started here: $(tail -n 1 "$work/start.log")"
  rm -rf "$work"
  exit 77
fi
trap 'bash "$src/scripts/slurm-localhost.sh" stop >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
export SLURM_CONF=$work/conf/slurm.conf

sed 's/^library = "HNBR70"/C10 = 0.7389\nC01 = 0.1847/' "$src/examples/annulus.toml" >"$work/annulus.toml"
cat >"$work/study.toml" <<'TOML'
[study]
name = "annulus_on_slurm"
base = "annulus.toml"
[[study.parameter]]
key = "material.C10"
values = [0.6, 0.7, -1.0]
[[study.parameter]]
key = "material.C01"
values = [0.15, 0.2]
TOML
"$bin" study "$work/study.toml" --out "$work/local" --jobs 2 -q
"$bin" study plan "$work/study.toml" --out "$work/cluster" -q
"$bin" study slurm "$work/cluster" --max-running 2 >"$work/submit.txt"
jid=$(sbatch --parsable "$work/cluster/slurm/array.sbatch")
mid=$(sbatch --parsable --dependency=afterany:"$jid" "$work/cluster/slurm/merge.sbatch")
echo "submitted array $jid and merge $mid"
for _ in $(seq 1 600); do
  squeue -h -j "$jid,$mid" 2>/dev/null | grep -q . || break
  sleep 0.5
done
if squeue -h -j "$jid,$mid" 2>/dev/null | grep -q .; then echo "FAIL: the jobs did not finish in 5 min"; exit 1; fi
[ -f "$work/cluster/results.csv" ] || { echo "FAIL: no merge (see $work/cluster/slurm/merge.out)"; cat "$work/cluster/slurm/merge.out" || true; exit 1; }
for f in results.csv summary.json report.md; do
  cmp -s "$work/local/$f" "$work/cluster/$f" || { echo "FAIL: $f differs between the local run and the Slurm array"; exit 1; }
done
echo "ok: $(($(wc -l <"$work/cluster/results.csv") - 1)) jobs on Slurm, merged files identical to the local run"
