#!/usr/bin/env bash
# A/B benchmark of the per-sample cost of two luz binaries (e.g. before and after a change,
# or the same binary without and with AOV layers): runs them interleaved A B A B … on one
# thread and reports the median and range of each one's process CPU time (user + sys).
#
#   benches/aov_overhead.sh BIN_A BIN_B SCENE [RUNS] [-- EXTRA FLAGS FOR BOTH]
#   B_FLAGS="--aov albedo,normal,depth" benches/aov_overhead.sh luz luz scenes/cornell.toml 9
#
# A_FLAGS / B_FLAGS add flags to one side only.
set -euo pipefail
a=$1 b=$2 scene=$3 runs=${4:-9}
shift $(( $# >= 4 ? 4 : 3 ))
[[ ${1:-} == -- ]] && shift
extra=("$@")
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cpu() { # BIN FLAGS... -> CPU seconds
  local bin=$1; shift
  TIMEFORMAT='%U %S'
  { time "$bin" render "$scene" --threads 1 -o "$out/x.exr" "$@" "${extra[@]}" >/dev/null 2>&1; } 2>"$out/t"
  awk '{printf "%.3f\n", $1 + $2}' "$out/t"
}
A=() B=()
for ((i = 0; i < runs; i++)); do
  # shellcheck disable=SC2086
  A+=("$(cpu "$a" ${A_FLAGS:-})")
  # shellcheck disable=SC2086
  B+=("$(cpu "$b" ${B_FLAGS:-})")
done
stats() { printf '%s\n' "$@" | sort -n | awk '{v[NR]=$1} END {m = (NR % 2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2; printf "median %.3f s, range %.3f–%.3f s (%d runs)", m, v[1], v[NR], NR}'; }
med() { printf '%s\n' "$@" | sort -n | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
echo "A: $(stats "${A[@]}")"
echo "B: $(stats "${B[@]}")"
awk -v a="$(med "${A[@]}")" -v b="$(med "${B[@]}")" 'BEGIN {printf "B/A median CPU time: %.4f (%+.2f %%)\n", b/a, (b/a-1)*100}'
# Paired ratios (each B over the A just before it) are less sensitive to drifting load.
r=()
for ((i = 0; i < runs; i++)); do r+=("$(awk -v a="${A[i]}" -v b="${B[i]}" 'BEGIN {printf "%.4f", b/a}')"); done
echo "paired B/A: $(printf '%s\n' "${r[@]}" | sort -n | awk '{v[NR]=$1} END {m = (NR % 2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2; printf "median %.4f, range %.4f–%.4f", m, v[1], v[NR]}')"
