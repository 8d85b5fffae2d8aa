#!/usr/bin/env bash
# Builds diaphragm with AddressSanitizer and UndefinedBehaviorSanitizer (gcc) in ./build-sanitize and runs
# the test suite under them. Any report fails the run: UBSan does not recover, ASan aborts on the first error,
# LeakSanitizer reports leaks at exit.
#   bash scripts/sanitize.sh            # the whole suite
#   bash scripts/sanitize.sh -R Config  # a subset (ctest -R/-E arguments are passed through)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DDIAPHRAGM_TEST_TIMEOUT=3600 >/dev/null
cmake --build build-sanitize -j "$(nproc)" 2>&1 | grep -vE '^\[ *[0-9]+%\]|^(Consolidate|Scanning|Built target)' || true
test -x build-sanitize/bin/diaphragm
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"
# Under the sanitizers the solver runs ~3x slower: a longer per-test timeout (the tests' TIMEOUT property,
# set above; ctest's --timeout covers only tests without one).
ctest --test-dir build-sanitize --output-on-failure -j "$(nproc)" "$@"
