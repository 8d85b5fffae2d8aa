#!/usr/bin/env bash
# Solver benchmark. Not a test: the figures depend on the machine and its load; quote them with the
# machine line this prints. Parts (all by default):
#   main     the main job (characterise examples/hfam.toml, fields and plots) RUNS times: wall median and
#            spread, CPU time, peak memory; per sweep: wall, CPU, equations, load steps (failed attempts),
#            Newton iterations, and per iteration the split assembly / factorisation / solve / rest
#   levels   the same characterisation at mesh levels 1-4 (mesh.level_scale 1, 0.7, 0.5, 0.3), per sweep
#            time against equations and the fitted exponent of time ~ equations^a (least squares, log-log)
#   matrix   convergence over the whole stroke for every sweep at LEVELS x pressures {0, 0.05} MPa x RD walls
#            {0.4, 0.6, 1.0} mm x CD thicknesses {0.3, 0.63, 1.0} mm (one characterisation per combination),
#            with the snaps each sweep passed (stable-path following, README "How the solver works")
#   bash bench/solver_bench.sh [main|levels|matrix ...]      env: RUNS=5 LEVELS="1 2 3 4" THREADS=0
#                                                             STABLE=1: the matrix on the stable path from the
#                                                             start (default: plain stepping, and the stable
#                                                             path for a sweep that stalls, on_stall)
#                                                             BIN=path: that binary (a copy, so that a rebuild
#                                                             during a long run does not change it)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${BIN:-build/bin/diaphragm}
[ -n "${BIN:-}" ] || bash scripts/build.sh >/dev/null
config=examples/hfam.toml
parts=("$@")
[ ${#parts[@]} -eq 0 ] && parts=(main levels matrix)
runs=${RUNS:-5}
threads=${THREADS:-0}
scales=(1 0.7 0.5 0.3)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"

# Per-sweep lines from the characterisation's "timing" notes, with the per-iteration split.
sweeps() {
  # fields after removing punctuation: 2 name, 3 p=, 5 wall, 8 CPU, 12 assembly, 15 factorisation, 17 count,
  # 18 LU fallbacks, 22 solves, 25 rest, 27 equations, 29 load steps, 32 failed, 35 iterations, 38 attempted,
  # 42 unstable modes, 44 snaps, 45 relaxations
  grep -a '^timing ' "$1" | sed -E 's/[(),;:]/ /g' |
    awk '{ it = $38 > 0 ? $38 : 1; nf = $17 > 0 ? $17 : 1; how = $0; sub(/.*rejected */, "", how)
      printf "  %-3s %-7s %6.2f s wall %6.2f s CPU %7d eq %3d steps (%2d failed) %4d its (%4d attempted), snaps %d (%d relaxations), unstable modes %d, %s; per iteration: assembly %5.1f ms, factorisation %5.1f ms (one %5.1f ms), solves %4.1f ms, rest %4.1f ms; LU fallbacks %d\n",
        $2, $3, $5, $8, $27, $29, $32, $35, $38, $44, $45, $42, how, 1000 * $12 / it, 1000 * $15 / it, 1000 * $15 / nf, 1000 * $22 / it, 1000 * $25 / it, $18 }'
}

run_once() {  # run_once OUT_DIR STDERR_FILE [extra args]: prints "wall cpu peak_kB exit_status"
  local out=$1 err=$2 status=0
  shift 2
  /usr/bin/time -f '%e %U %S %M' -o "$tmp/time" "$bin" characterise "$config" --out "$out" --threads "$threads" "$@" \
    >"$err.out" 2>"$err" || status=$?
  tail -1 "$tmp/time" | awk -v s="$status" '{ printf "%s %.2f %s %s\n", $1, $2 + $3, $4, s }'
}

for part in "${parts[@]}"; do
  case $part in
  main)
    echo "== main job: characterise $config (fields and plots), $runs runs, threads=$threads (0: one per core)"
    : >"$tmp/walls"
    for i in $(seq "$runs"); do
      read -r wall cpu peak status < <(run_once "$tmp/out$i" "$tmp/err$i")
      echo "$wall" >>"$tmp/walls"
      echo "  run $i: wall $wall s, CPU $cpu s, peak memory $((peak / 1024)) MiB, exit status $status"
    done
    sort -n "$tmp/walls" | awk '{ v[NR] = $1 } END { printf "  wall: median %.2f s, min %.2f s, max %.2f s\n", v[int((NR + 1) / 2)], v[1], v[NR] }'
    echo "  per sweep (run 1):"
    sweeps "$tmp/err1"
    ;;
  levels)
    echo "== mesh levels 1-4 (--no-fields), threads=$threads"
    : >"$tmp/fit"
    for k in 0 1 2 3; do
      s=${scales[$k]}
      echo "-- level $((k + 1)) (mesh.level_scale = $s)"
      read -r wall cpu peak status < <(run_once "$tmp/lv$k" "$tmp/lerr$k" --no-fields --set mesh.level_scale="$s")
      echo "  whole job: wall $wall s, CPU $cpu s, peak memory $((peak / 1024)) MiB, exit status $status"
      sweeps "$tmp/lerr$k"
      grep -av 'DID NOT COMPLETE' "$tmp/lerr$k" |
        sed -nE 's/^timing ([^ ]+) p=([0-9.]+) MPa: ([0-9.]+) s wall.*; ([0-9]+) equations.*/\1_p\2 \4 \3/p' >>"$tmp/fit"
    done
    echo "  fitted exponent a of sweep time ~ equations^a over the levels (least squares in log-log):"
    awk '{ n[$1]++; x = log($2); y = log($3); sx[$1] += x; sy[$1] += y; sxx[$1] += x * x; sxy[$1] += x * y }
      END { for (k in n) if (n[k] > 1) printf "    %-10s a = %.2f (%d levels)\n", k, (n[k] * sxy[k] - sx[k] * sy[k]) / (n[k] * sxx[k] - sx[k] * sx[k]), n[k] }' "$tmp/fit" | sort
    ;;
  matrix)
    levels=${LEVELS:-1 2 3 4}
    stable=()
    [ "${STABLE:-0}" = 1 ] && stable=(--set solver.stepping.stable_path=true)
    echo "== convergence matrix: levels $levels x p {0, 0.05} MPa x RD wall {0.4, 0.6, 1.0} x CD thickness {0.3, 0.63, 1.0} mm${stable:+, stable path}"
    ok=0 bad=0
    for lv in $levels; do
      s=${scales[$((lv - 1))]}
      for w in 0.4 0.6 1.0; do
        # CD thickness paired with the wall; 1.0 mm needs shallower corrugations to fit (the builder checks)
        case $w in 0.4) cdt=0.3 depth=0.5 ;; 0.6) cdt=0.63 depth=0.5 ;; *) cdt=1.0 depth=0.35 ;; esac
        read -r wall cpu peak status < <(run_once "$tmp/m" "$tmp/merr" --no-fields --set mesh.level_scale="$s" \
          --set rd.wall_thickness="$w" --set cd.thickness="$cdt" --set cd.corrugation_depth="$depth" \
          --set 'characterise.rd.pressures=[0.0, 0.05]' --set 'characterise.cd.pressures=[0.0, 0.05]' \
          --set 'characterise.rd.fit=[-1.0, 1.0]' "${stable[@]}")
        n_bad=$(grep -ac 'DID NOT COMPLETE' "$tmp/merr" || true)
        if [ "$status" = 0 ] && [ "$n_bad" = 0 ]; then ok=$((ok + 1)); verdict="every sweep over its whole stroke or to where it stopped past a crease"
        else bad=$((bad + 1)); verdict="FAILED ($n_bad sweeps stalled; $(grep -a -m1 -o 'towards [^:]*' "$tmp/merr" || grep -a -m1 'diaphragm:' "$tmp/merr"))"; fi
        echo "  level $lv, RD wall $w, CD $cdt: $verdict (wall $wall s)"
        sweeps "$tmp/merr" | sed 's/; per iteration.*//'
        grep -a ' snaps at \| stopped at the crease\| creases: ' "$tmp/merr.out" | sed 's/^ */    /' || true
      done
    done
    echo "  $ok combinations converged, $bad failed"
    ;;
  *) echo "unknown part '$part' (main, levels, matrix)" >&2; exit 2 ;;
  esac
done
