#!/usr/bin/env bash
# Builds empc with AddressSanitizer and UndefinedBehaviorSanitizer (build-asan/, -O1 -g1)
# and runs every test with any sanitizer report fatal. Exits non-zero on a build failure, a test
# failure or a sanitizer report. Options: EMPC_ASAN_BUILD_DIR (default build-asan), EMPC_JOBS
# (default 2), EMPC_UNITY (default 1, as in build.sh), EMPC_SANITIZE_ALL (see below), extra arguments
# go to ctest (e.g. -L cli, -R Solution).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${EMPC_ASAN_BUILD_DIR:-$root/build-asan}
jobs=${EMPC_JOBS:-2}
start=$(date +%s)

# -O1 -g1 (line tables): the sanitizers' usual optimisation level, and gcc compiles the Eigen-heavy code
# about twice as fast as with -O2 -g; reports still name file and line.
unity=$([ "${EMPC_UNITY:-1}" = 0 ] && echo OFF || echo ON)
cmake -S "$root" -B "$build" -G Ninja "-DCMAKE_UNITY_BUILD=$unity" -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
  -DEMPC_SANITIZE=ON -DEMPC_WERROR=ON -DEMPC_BUILD_BENCH=OFF -DEMPC_BUILD_PYTHON=OFF >/dev/null
cmake --build "$build" -j "$jobs"
built=$(date +%s)

# halt_on_error + abort: a report kills the test process, so ctest sees a failure. detect_leaks: the
# CLI tests run the instrumented binary, whose leaks count too.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:detect_invalid_pointer_pairs=0"
export UBSAN_OPTIONS="halt_on_error=1:abort_on_error=1:print_stacktrace=1"
# Five tests repeat, on the largest instances (FJ-5's mpQP and tree, FJ-4's merge, FJ-8's regions against
# the region of interest, FJ-10's tree), code that smaller tests run here too (FJ-1 .. FJ-4, the FJ-3
# trees, lattices and merges, the thin wedges of the least-distance and tree tests); under the
# sanitizers the first three took 410 of 1305 test-seconds. So does the POP100 sweep (Set/Pop100.*: the solver and verify on 85 public
# problems; the degenerate and random problems of the mpqp and explicit tests run here). They run in
# the plain build (scripts/test.sh); EMPC_SANITIZE_ALL=1 runs them here as well.
exclude=()
if [ "${EMPC_SANITIZE_ALL:-0}" = 0 ]; then
  exclude=(-E '^(CortexM4\.FlexibleJointFloatControllersFitInFlash|Merge\.Fj4MergedLawEqualsOriginal|Horizons/FlexibleJoint\.MatchesOnlineQpWithoutHoles/5|Set/Pop100\..*|LargeLaw\.Fj10TreeAnswersAsTheSequentialSearch|Mpqp\.Fj8RegionsLieInTheRegionOfInterest)$')
fi
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 1800 "${exclude[@]}" "$@"
end=$(date +%s)
echo "sanitize: build $((built - start)) s, tests $((end - built)) s, total $((end - start)) s"
