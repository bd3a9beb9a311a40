#!/usr/bin/env bash
# Convergence of the dynamic level's physics step: re-scores a finished study's
# post-evaluation teams (G1..GR, D1+C1..DR+CR) at the dynamic level with 1, 2 and 4
# physics steps per control step (`dynamic.physics_steps`; each halves the step of the one
# before) over the study's post-evaluation trials, and prints per team kind the mean score
# (over runs, a team's score its mean over trials) and the change when the step is halved.
#
#   bench/convergence.sh STUDY [TRIALS] [ATTA_BINARY]
#
# TRIALS defaults to the study's posteval.trials; the binary to target/release/atta.
set -euo pipefail
study=${1:?usage: bench/convergence.sh STUDY [TRIALS] [ATTA_BINARY]}
trials=${2:-}
bin=$(realpath "${3:-target/release/atta}")
runs=$(find "$study/evolution/generalist" -maxdepth 1 -name 'run-*' -type d | wc -l)
[ "$runs" -gt 0 ] || { echo "no runs in $study/evolution/generalist" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
flags=()
[ -n "$trials" ] && flags+=(--trials "$trials")
# mean_of TEAM STEPS: the team's mean score over its trials.
mean_of() {
  "$bin" team --study "$study" --team "$1" "${flags[@]}" --threads 0 \
    --set model.fidelity=dynamic --set "dynamic.physics_steps=$2" \
    --out "$tmp/t.csv" --force >/dev/null
  awk -F, 'NR > 1 { s += $3; n++ } END { printf "%.6f\n", s / n }' "$tmp/t.csv"
}
echo "kind steps mean_score" >"$tmp/table"
for steps in 1 2 4; do
  for i in $(seq 1 "$runs"); do
    echo "generalist $steps $(mean_of "G$i" "$steps")" >>"$tmp/table"
    echo "specialist $steps $(mean_of "D$i+C$i" "$steps")" >>"$tmp/table"
  done
done
awk 'NR > 1 { s[$1 " " $2] += $3; n[$1 " " $2]++ }
  END {
    printf "%-11s %8s %8s %8s %14s %14s\n", "team kind", "1 step", "2 steps", "4 steps", "2 vs 1 step", "4 vs 2 steps"
    split("generalist specialist", kinds, " ")
    for (k = 1; k <= 2; k++) {
      K = kinds[k]
      for (j = 1; j <= 4; j *= 2) m[j] = s[K " " j] / n[K " " j]
      printf "%-11s %8.3f %8.3f %8.3f %+14.3f %+14.3f\n", K, m[1], m[2], m[4], m[2] - m[1], m[4] - m[2]
    }
  }' "$tmp/table"
label=${trials:-posteval.trials}
echo "($runs runs per kind; team means over $label trials each; physics step = control period / steps)"
