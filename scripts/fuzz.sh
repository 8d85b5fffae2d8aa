#!/usr/bin/env bash
# Fuzzes the input readers with libFuzzer (clang, with AddressSanitizer and UndefinedBehaviorSanitizer) in
# ./build-fuzz: the configuration reader (TOML), the diaphragm builders, the voltage series (CSV) and the
# parameter file (JSON), each for SECONDS (default 600), seeded with the shipped examples, the committed
# corpus (tests/fuzz/corpus/) and the bad-input catalogue. A finding (crash, sanitizer report, unexpected
# exception, hang over 10 s) is saved to build-fuzz/findings/HARNESS/ and fails the run; copy it into
# tests/fuzz/corpus/HARNESS/ so that the replay test keeps it.
#   bash scripts/fuzz.sh            # all four, 10 minutes each
#   bash scripts/fuzz.sh 60 csv     # one harness for a minute
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-600}
shift || true
HARNESSES=${*:-config geometry csv json}
bash scripts/install-deps.sh --fuzz
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DDIAPHRAGM_FUZZ=ON >/dev/null
targets=""
for h in $HARNESSES; do targets="$targets fuzz_$h"; done
cmake --build build-fuzz -j "$(nproc)" --target $targets test_app 2>&1 | grep -E 'error|warning: unused' || true
corpus=build-fuzz/corpus
rm -rf "$corpus" build-fuzz/findings
mkdir -p "$corpus"
DIAPHRAGM_DUMP_CATALOGUE="$corpus/catalogue" build-fuzz/bin/test_app --gtest_filter='BadInputCatalogueSize*' >/dev/null
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"
status=0
for h in $HARNESSES; do
  dir="$corpus/$h"
  mkdir -p "$dir" "build-fuzz/findings/$h"
  if [ -d "tests/fuzz/corpus/$h" ]; then cp -r "tests/fuzz/corpus/$h/." "$dir/"; fi
  case $h in
    config) cp examples/*.toml tests/data/*.toml "$corpus"/catalogue/toml/* "$dir/" ;;
    json) cp examples/*.json "$corpus"/catalogue/json/* "$dir/" ;;
    csv) cp "$corpus"/catalogue/csv/* "$dir/" ;;
  esac
  echo "fuzz_$h: $(ls "$dir" | wc -l) seeds, ${SECONDS_EACH} s" >&2
  if ! build-fuzz/bin/fuzz_$h -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="build-fuzz/findings/$h/" "$dir" 2>build-fuzz/fuzz_$h.log; then
    status=1
  fi
  grep -E '^(stat::number_of_executed_units|stat::peak_rss_mb|#[0-9]+ *DONE)' build-fuzz/fuzz_$h.log | tr '\n' ' ' >&2
  echo >&2
  if ls build-fuzz/findings/$h/* >/dev/null 2>&1; then
    echo "fuzz_$h: FINDINGS in build-fuzz/findings/$h/ (see build-fuzz/fuzz_$h.log)" >&2
    status=1
  else
    echo "fuzz_$h: no finding" >&2
  fi
done
exit $status
