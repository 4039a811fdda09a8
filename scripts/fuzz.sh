#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang (ASan + UBSan + libFuzzer, build-fuzz/) and runs
# each for SECONDS seconds (default 30) from its seed corpus in fuzz/corpus/<target>/. Fails on the
# first crash, sanitizer report or timeout; the reproducer is left in build-fuzz/artifacts/.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]   (targets: spec mpqp_json solution solution_binary evaluate)
# EMPC_UNITY=0 compiles file by file (default 1, as in build.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-30}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=(spec mpqp_json solution solution_binary evaluate); fi
build=${EMPC_FUZZ_BUILD_DIR:-$root/build-fuzz}
jobs=${EMPC_JOBS:-2}
cxx=${CXX_FUZZ:-$(command -v clang++ || command -v clang++-14)}

start=$(date +%s)
unity=$([ "${EMPC_UNITY:-1}" = 0 ] && echo OFF || echo ON)
CXX="$cxx" cmake -S "$root/fuzz" -B "$build" -G Ninja "-DCMAKE_UNITY_BUILD=$unity" "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" >/dev/null
cmake --build "$build" -j "$jobs"
built=$(date +%s)
echo "fuzz: built in $((built - start)) s"

export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1"
export UBSAN_OPTIONS="halt_on_error=1:abort_on_error=1:print_stacktrace=1"
mkdir -p "$build/artifacts"
status=0
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"  # a working copy: new inputs do not pollute the seed corpus
  mkdir -p "$corpus"
  cp -n "$root/fuzz/corpus/$t/"* "$corpus/" 2>/dev/null || true
  dict=()
  if [ -f "$root/fuzz/$t.dict" ]; then dict=(-dict="$root/fuzz/$t.dict"); fi
  echo "fuzz: $t for $seconds s"
  if ! "$build/fuzz_$t" "$corpus" "${dict[@]}" -max_total_time="$seconds" -max_len=8192 -timeout=10 \
      -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$build/artifacts/$t-" \
      >"$build/$t.log" 2>&1; then
    echo "fuzz: $t FAILED (log: $build/$t.log)"
    tail -n 40 "$build/$t.log"
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$build/$t.log" | sed "s/^/fuzz: $t /"
  fi
done
end=$(date +%s)
echo "fuzz: total $((end - start)) s"
exit $status
