#!/usr/bin/env bash
# Builds empc with AddressSanitizer and UndefinedBehaviorSanitizer (build-asan/, -O1 -g1)
# and runs every test with any sanitizer report fatal. Exits non-zero on a build failure, a test
# failure or a sanitizer report. Options: EMPC_ASAN_BUILD_DIR (default build-asan), EMPC_JOBS
# (default 2), extra arguments go to ctest (e.g. -L cli, -R Solution).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EMPC_ASAN_BUILD_DIR:-$root/build-asan}
jobs=${EMPC_JOBS:-2}
start=$(date +%s)

# -O1 -g1 (line tables): the sanitizers' usual optimisation level, and gcc compiles the Eigen-heavy code
# about twice as fast as with -O2 -g; reports still name file and line.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
  -DEMPC_SANITIZE=ON -DEMPC_WERROR=ON -DEMPC_BUILD_BENCH=OFF -DEMPC_BUILD_PYTHON=OFF >/dev/null
cmake --build "$build" -j "$jobs"
built=$(date +%s)

# halt_on_error + abort: a report kills the test process, so ctest sees a failure. detect_leaks: the
# CLI tests run the instrumented binary, whose leaks count too.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:detect_invalid_pointer_pairs=0"
export UBSAN_OPTIONS="halt_on_error=1:abort_on_error=1:print_stacktrace=1"
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 1800 "$@"
end=$(date +%s)
echo "sanitize: build $((built - start)) s, tests $((end - built)) s, total $((end - start)) s"
