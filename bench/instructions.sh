#!/usr/bin/env bash
# Instructions per robot-step (callgrind, independent of machine load) of an `atta` binary,
# for the two cases of `atta bench`: the 1-robot 240 s generalist episode and the 2-robot
# 300 s post-evaluation trial.
#
#   bench/instructions.sh [ATTA_BINARY] [--swarm N]   (default: target/release/atta)
#
# --swarm N: instead, one N-robot swarm case of `atta bench --robots N` (30 s episodes, the
# default 2 m of width per robot), as the difference between 2 episodes and 1.
#
# Each case is measured alone (see bench/common.sh) as the difference between 20 and 2
# episodes of the whole process, so start-up cancels out; both cases run the same
# episodes on every binary. Needs valgrind.
set -euo pipefail
bin=target/release/atta swarm=
while [ $# -gt 0 ]; do
  case $1 in
    --swarm) swarm=$2; shift 2 ;;
    *) bin=$1; shift ;;
  esac
done
bin=$(realpath "$bin")
command -v valgrind >/dev/null || { echo "valgrind is needed" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/common.sh"
write_configs

# ir CONFIG EPISODES_FLAG: prints the instructions of `bench --config CONFIG --episodes N`.
ir() {
  if ! valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" \
    "$bin" bench --config "$1" --episodes "$2" >"$tmp/table" 2>"$tmp/vg"; then
    cat "$tmp/vg" >&2
    exit 1
  fi
  grep -o 'refs: *[0-9,]*' "$tmp/vg" | tr -dc '0-9'
  echo
}

# case_ NAME CONFIG FLAG_FOR_2 FLAG_FOR_20 ROBOT_STEPS_PER_EPISODE
case_() {
  local a b
  a=$(ir "$2" "$3")
  b=$(ir "$2" "$4")
  awk -v n="$1" -v a="$a" -v b="$b" -v s="$5" 'BEGIN {
    printf "%-18s %6.0f instructions per robot-step (18 episodes, %.0f M instructions)\n",
      n, (b - a) / (18 * s), (b - a) / 1e6 }'
}
echo "$bin"
if [ -n "$swarm" ]; then
  printf '[posteval]\ntime = 30.0\n' >"$tmp/swarm.toml"
  # swarm_ CONFIG EPISODES: instructions of one swarm bench run.
  swarm_() {
    valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$bin" bench --config "$1" \
      --robots "$swarm" --episodes "$2" >"$tmp/table" 2>"$tmp/vg" || { cat "$tmp/vg" >&2; exit 1; }
    grep -o 'refs: *[0-9,]*' "$tmp/vg" | tr -dc '0-9'
    echo
  }
  a=$(swarm_ "$tmp/swarm.toml" 1)
  b=$(swarm_ "$tmp/swarm.toml" 2)
  awk -v n="$swarm" -v a="$a" -v b="$b" 'BEGIN {
    printf "swarm_%-12s %6.0f instructions per robot-step (1 episode of 300 steps, %.0f M instructions)\n",
      n, (b - a) / (300 * n), (b - a) / 1e6 }'
  exit 0
fi
case_ single_robot_240s "$tmp/single.toml" 2 20 2400
case_ two_robots_300s "$tmp/team.toml" "$(episodes_flag "$bin" 2)" "$(episodes_flag "$bin" 20)" 6000
