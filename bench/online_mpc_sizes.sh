#!/usr/bin/env bash
# usage: bench/online_mpc_sizes.sh [BUILD_DIR]   (default: build; run from the project's root)
# Flash and RAM on the Cortex-M4F of the generated float controllers of the flexible joint: the online
# MPC (empc codegen --controller mpc) for FJ-5, FJ-10 and FJ-20, beside the explicit law (empc solve, then
# empc codegen with its defaults) for FJ-5 and FJ-10 (about 30 s of the 2-core machine; EXPLICIT_FJ10=0
# skips it). Sizes are
# arm-none-eabi-size -A of the object file (-Os); the stack bound is the sum of every function's frame
# (-fstack-usage). Prints a Markdown table, then the measured iteration statements.
set -euo pipefail
build=${1:-build}
empc=$build/apps/empc/empc
spec=examples/flexible_joint.toml
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cpu="-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os"

# size DIR PREFIX -> "text rodata data+bss stack"
size_of() {
  (cd "$1" && arm-none-eabi-gcc -std=c99 -Wall -Wextra -Werror -pedantic -fstack-usage $cpu -c "$2.c" -o "$2.o")
  local sizes stack
  sizes=$(arm-none-eabi-size -A "$1/$2.o" | awk '$1 ~ /^\.text/ {t += $2} $1 ~ /^\.rodata/ {r += $2}
    $1 ~ /^\.(data|bss)/ {d += $2} END {print t + 0, r + 0, d + 0}')
  stack=$(awk -F'\t' '{s += $2} END {print s + 0}' "$1/$2.su")
  echo "$sizes $stack"
}

row() {  # NAME DIR PREFIX WHAT
  read -r text rodata ram stack < <(size_of "$2" "$3")
  printf '| %s | %s | %d B | %d B | %.1f KiB | %d B + stack <= %d B |\n' "$1" "$4" "$text" "$rodata" \
    "$(echo "($text + $rodata) / 1024" | bc -l)" "$ram" "$stack"
}

echo "| controller | what the tables hold | .text | .rodata | flash | RAM (.data + .bss) |"
echo "| --- | --- | ---: | ---: | ---: | ---: |"
statements=()
for n in 5 10 20; do
  out=$("$empc" codegen "$spec" --controller mpc --set "mpc.horizon=$n" -o "$work/online$n")
  vars=$(sed -n 's/.*a QP of \([0-9]*\) variables and \([0-9]*\) constraints.*/n = \1, m = \2/p' <<<"$out")
  row "FJ-$n online MPC" "$work/online$n" empc_controller "the condensed QP ($vars)"
  statements+=("FJ-$n: $(sed -n 's/^  iterations: //p' <<<"$out")")
done
explicit=(5)
if [[ ${EXPLICIT_FJ10:-1} == 1 ]]; then explicit+=(10); fi
for n in "${explicit[@]}"; do
  "$empc" solve "$spec" --set "mpc.horizon=$n" -o "$work/fj$n.json" >/dev/null 2>&1
  out=$("$empc" codegen "$work/fj$n.json" -o "$work/explicit$n" 2>/dev/null)
  regions=$(sed -n 's/.*: a law of \([0-9]*\) regions.*/\1/p' <<<"$out")
  row "FJ-$n explicit law" "$work/explicit$n" empc_controller "$regions regions (the default tree)"
  if [[ $n == 5 ]]; then
    out=$("$empc" codegen "$spec" --controller mpc --set "mpc.horizon=$n" -o "$work/online_partition$n" \
      --partition "$work/fj$n.json" | sed "s|$work/||")
    statements+=("FJ-$n with the partition: $(sed -n 's/^  iterations: //p' <<<"$out")")
  fi
done
echo
for s in "${statements[@]}"; do echo "* $s"; done
