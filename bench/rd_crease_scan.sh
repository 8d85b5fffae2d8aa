#!/usr/bin/env bash
# Where the rolling diaphragm creases, over the designs Table 6 allows (issue 12). Not a test: a design scan.
# For each piston diameter x wall thickness it characterises the RD of examples/calibrate_table6.toml over the
# paper's whole stroke (-1..6 mm) on the stable path and prints k1 and kv1 (the fits' slopes), the largest
# stress in the fit window, the last station going out from x = 0 whose stress is below the allowable and
# whose mesh is not folded (smallest J outside the exclusion radius >= 0.5, calib/characterisation.hpp), the
# first folded station, and the snaps the stable path passed at p = 0. Each design is an independent job.
#   bash bench/rd_crease_scan.sh                env: PISTONS="9.4 10.0 10.6" WALLS="0.65 0.70 0.75" JOBS=2
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh >/dev/null
bin=$PWD/build/bin/diaphragm
config=$PWD/examples/calibrate_table6.toml
pistons=${PISTONS:-9.4 10.0 10.6}
walls=${WALLS:-0.65 0.70 0.75}
jobs=${JOBS:-2}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"
for d in $pistons; do for t in $walls; do echo "$d $t"; done; done >"$tmp/designs"
# One design: the RD only (the CD is the file's, characterised too but not read), one thread per job.
run() {
  local out="$tmp/d$1_t$2"
  if "$bin" characterise "$config" --out "$out" --threads 1 --quiet --no-fields \
    --set rd.piston_diameter="$1" --set rd.wall_thickness="$2" >"$out.log" 2>&1; then
    echo ok >"$out.status"
  else
    echo "failed ($(tail -1 "$out.log"))" >"$out.status"
  fi
}
export -f run
export bin config tmp
xargs -P "$jobs" -L 1 bash -c 'run "$0" "$1"' <"$tmp/designs"
allowable=$(awk 'BEGIN { printf "%.4f", 18.2 / 3 }')  # HNBR 70, safety factor 3 (the file's material)
printf "%-9s %-8s %-8s %-12s %-16s %-26s %-15s %s\n" "piston_mm" "wall_mm" "k1_N/mm" "kv1_mm3/mm" \
  "fit_window_MPa" "clean_to_x_mm (MPa there)" "folded_from_mm" "snaps_at_p0_x_mm"
while read -r d t; do
  out="$tmp/d${d}_t${t}"
  if [ "$(cat "$out.status")" != ok ]; then
    printf "%-9s %-8s %s\n" "$d" "$t" "$(cat "$out.status")"
    continue
  fi
  json="$out/characterisation.json"
  # The RD is the file's first diaphragm: its force fit's and volume fit's slopes come first.
  read -r k kv < <(grep -m2 '"slope"' "$json" | sed -E 's/.*: ([^,]*),?/\1/' | tr '\n' ' '; echo)
  snaps=$(awk '/"rd"/ { rd = 1 } /"cd"/ { rd = 0 } rd && /"p_MPa": 0.0,/ { p0 = 1 } rd && p0 && /"x_mm"/ {
      gsub(/[",]/, ""); printf "%s%.3f", n++ ? " " : "", $2; p0 = 0 }' "$json")
  awk -F, -v a="$allowable" -v d="$d" -v t="$t" -v k="$k" -v kv="$kv" -v snaps="${snaps:-none}" '
    NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
    { x[NR] = $col["x_mm"]; s[NR] = $col["max_von_mises_excl_MPa"]; J[NR] = $col["min_J_excl"]; n = NR }
    END {
      win = 0; clean = ""; fold = "none"
      for (i = 2; i <= n; ++i) if (x[i] >= -1 && x[i] <= 4 && s[i] > win) win = s[i]
      for (i = 2; i <= n; ++i) if (x[i] >= 0) {
        if (J[i] < 0.5 && fold == "none") fold = x[i] + 0
        if (clean_done == 0 && (s[i] > a || J[i] < 0.5)) clean_done = 1
        if (clean_done == 0) { clean = x[i] + 0; cs = s[i] }
      }
      printf "%-9s %-8s %-8.3f %-12.1f %-16.2f %-26s %-15s %s\n", d, t, k, kv, win,
        clean == "" ? "none" : sprintf("%s (%.2f)", clean, cs), fold, snaps
    }' "$out/rd_curve.csv"
done <"$tmp/designs"
echo "allowable $allowable MPa; Table 6: k1 = 2.182 N/mm, kv1 = 133.6 mm3/mm (5 %: 2.073-2.291, 126.9-140.3)"
