#!/usr/bin/env bash
# Where the rolling diaphragm creases, over the designs Table 6 allows. Not a test: a design scan.
# For each piston diameter x wall thickness it characterises the RD of examples/calibrate_table6.toml over the
# paper's whole stroke (-1..6 mm) and prints k1 and kv1 (the fits' slopes over -1..FIT_HI mm), the crease's
# onset at p = 0, the usable stroke, where branches stopped past the crease, and the largest stress before
# the crease (outside the exclusion radius). Each design is an independent job.
#   bash bench/rd_crease_scan.sh                env: PISTONS="9.4 10.0 10.6" WALLS="0.65 0.70 0.75" JOBS=2 FIT_HI=2.0
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh >/dev/null
bin=$PWD/build/bin/diaphragm
config=$PWD/examples/calibrate_table6.toml
pistons=${PISTONS:-9.4 10.0 10.6}
walls=${WALLS:-0.65 0.70 0.75}
jobs=${JOBS:-2}
FIT_HI=${FIT_HI:-2.0}  # the fit window's end (mm): before the creases, so that every design gives a k1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"
for d in $pistons; do for t in $walls; do echo "$d $t"; done; done >"$tmp/designs"
# One design: the RD only (the CD is the file's, characterised too but not read), one thread per job.
run() {
  local out="$tmp/d$1_t$2"
  if "$bin" characterise "$config" --out "$out" --threads 1 --quiet --no-fields \
    --set rd.piston_diameter="$1" --set rd.wall_thickness="$2" --set "characterise.rd.fit=[-1.0, $FIT_HI]" \
    >"$out.log" 2>&1; then
    echo ok >"$out.status"
  else
    echo "failed ($(tail -1 "$out.log"))" >"$out.status"
  fi
}
export -f run
export bin config tmp FIT_HI
xargs -P "$jobs" -L 1 bash -c 'run "$0" "$1"' <"$tmp/designs"
printf "%-9s %-8s %-8s %-11s %-12s %-15s %-17s %s\n" "piston_mm" "wall_mm" "k1_N/mm" "kv1_mm3/mm" \
  "onset_p0_mm" "usable_mm" "stopped_at_mm(p)" "max_before_crease_MPa"
while read -r d t; do
  out="$tmp/d${d}_t${t}"
  if [ "$(cat "$out.status")" != ok ]; then
    printf "%-9s %-8s %s\n" "$d" "$t" "$(cat "$out.status")"
    continue
  fi
  json="$out/characterisation.json"
  # The RD is the file's first diaphragm: its force fit's and volume fit's slopes come first, then its
  # stress check (crease onset, usable stroke, where its branches stopped, the maximum before the crease).
  read -r k kv < <(grep -m2 '"slope"' "$json" | sed -E 's/.*: ([^,]*),?/\1/' | tr '\n' ' '; echo)
  rd=$(awk '/"cd": \{|"name": "cd"/ { exit } { print }' "$json")
  onset=$(echo "$rd" | grep -m1 '"onset_x_mm"' | sed -E 's/.*: ([^,]*),?/\1/')
  usable=$(echo "$rd" | grep -A2 '"usable_stroke_mm"' | tail -2 | tr -d ' ,' | tr '\n' ' ')
  stops=$(echo "$rd" | awk '/"stopped_at_crease"/ { s = 1 } s && /"at":/ { gsub(/[",]/, ""); printf "%s%.2f", n++ ? " " : "", $2 }')
  stops=$(echo "$rd" | awk '/"stopped_at_crease"/ { s = 1 } s && /"p_MPa":/ { gsub(/[",]/, ""); p = $2 } s && /"at":/ {
      gsub(/[",]/, ""); printf "%s%.2f(%g)", n++ ? " " : "", $2, p }')
  smax=$(echo "$rd" | grep -m1 '"max_von_mises_outside_exclusion_MPa"' | sed -E 's/.*: ([^,]*),?/\1/')
  printf "%-9s %-8s %-8.3f %-11.1f %-12s %-15s %-17s %.2f\n" "$d" "$t" "$k" "$kv" \
    "$(printf '%.2f' "${onset:-nan}")" "$(echo $usable | awk '{ printf "%.2f..%.2f", $1, $2 }')" "${stops:-none}" "$smax"
done <"$tmp/designs"
echo "Table 6: k1 = 2.182 N/mm, kv1 = 133.6 mm3/mm (5 %: 2.073-2.291, 126.9-140.3); fit window -1..${FIT_HI} mm"
