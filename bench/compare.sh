#!/usr/bin/env bash
# Side-by-side speed of the current tree against an older revision, on this machine, in
# one run: both binaries are built (release, each with its own Cargo profile) and run in
# alternating order, round after round, so drifts in machine load hit both alike.
#
#   bench/compare.sh OLD_REV [--rounds N] [--episodes N] [--reproduce] [--threads N]
#                            [--swarm SIZES] [--seconds S]
#
# Default: the two cases of `atta bench` (1-robot 240 s episode, 2-robot 300 s trial), each
# alone (see bench/common.sh), N episodes (default 300) per binary and round; prints every
# round's ms per episode, the speed-ups (old time / new time) and their medians.
# --reproduce: the whole default `atta reproduce` per binary and round (on --threads, default
# 2), wall and CPU time from /usr/bin/time; also checks that every output
# file except timing.csv and provenance.jsonl is byte-identical between the two binaries.
# --swarm SIZES: `atta bench --robots SIZES --seconds S` (default 1,2,10,100,1000 and 3 s
# per size) per binary and round; prints each round's CPU µs per robot-step per size, then
# per size the medians, the speed-up and each binary's median ratio to N = 2.
#
# The old revision is exported with `git archive` into target/compare/REV (under
# CARGO_TARGET_DIR when set; kept, so a second run reuses its build). Other processes on
# the machine make wall-clock ratios noisy: run it on a quiet machine, or more rounds.
set -euo pipefail
usage() { sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ $# -ge 1 ] || usage
old_rev=$1
shift
rounds=5 episodes=300 reproduce=0 threads=2 swarm= seconds=3
while [ $# -gt 0 ]; do
  case $1 in
    --rounds) rounds=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --reproduce) reproduce=1; shift ;;
    --swarm) swarm=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    *) usage ;;
  esac
done
root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
cd "$root"
rev=$(git rev-parse --short "$old_rev^{commit}")
# Each tree builds into its own target folder, whatever CARGO_TARGET_DIR says (an
# exported one would put both binaries in one place, the second build over the first).
new_target=${CARGO_TARGET_DIR:-$root/target}
old_src=$new_target/compare/$rev
if [ ! -x "$old_src/target/release/atta" ]; then
  echo "building $rev in $old_src ..." >&2
  rm -rf "$old_src" && mkdir -p "$old_src"
  git archive "$rev" | tar -x -C "$old_src"
  (cd "$old_src" && CARGO_TARGET_DIR="$old_src/target" cargo build --release --quiet --bin atta)
fi
echo "building the current tree ..." >&2
CARGO_TARGET_DIR="$new_target" cargo build --release --quiet --bin atta
old=$old_src/target/release/atta
new=$new_target/release/atta
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "old: $rev ($old)"
echo "new: $(git rev-parse --short HEAD)$(git diff --quiet HEAD || echo '+changes') ($new)"
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"

median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

if [ -n "$swarm" ]; then
  # One JSON line per binary and round: {"old"|"new": {N: CPU µs per robot-step}}.
  for r in $(seq 1 "$rounds"); do
    if [ $((r % 2)) -eq 1 ]; then order="old new"; else order="new old"; fi
    for b in $order; do
      bin=$old; [ "$b" = new ] && bin=$new
      "$bin" bench --robots "$swarm" --seconds "$seconds" --json >"$tmp/$b.json"
    done
    python3 - "$r" "$order" "$tmp/old.json" "$tmp/new.json" <<'PY' | tee -a "$tmp/rounds"
import json, sys
r, order, old, new = sys.argv[1:]
cpu = {k: {c["robots"]: c["cpu_us_per_robot_step"] for c in json.load(open(f))["swarms"]}
       for k, f in (("old", old), ("new", new))}
print(json.dumps({"round": int(r), "order": order, **cpu}))
PY
  done
  python3 - "$tmp/rounds" <<'PY'
import json, statistics, sys
rounds = [json.loads(l) for l in open(sys.argv[1])]
sizes = sorted(int(n) for n in rounds[0]["new"])
med = lambda k, n: statistics.median(r[k][str(n)] for r in rounds)
ratio = lambda k, n: statistics.median(r[k][str(n)] / r[k]["2"] for r in rounds)
has2 = "2" in rounds[0]["new"]
print(f"{'N':>6} {'old CPU us':>11} {'new CPU us':>11} {'speed-up':>9}" + (f" {'old ratio to N=2':>17} {'new ratio to N=2':>17}" if has2 else ""))
for n in sizes:
    line = f"{n:>6} {med('old', n):>11.3f} {med('new', n):>11.3f} {statistics.median(r['old'][str(n)] / r['new'][str(n)] for r in rounds):>8.3f}x"
    if has2:
        line += f" {ratio('old', n):>16.2f}x {ratio('new', n):>16.2f}x"
    print(line)
print(f"(medians over {len(rounds)} rounds, binaries alternating; CPU µs per robot-step of the process)")
PY
elif [ $reproduce -eq 0 ]; then
  . "$root/bench/common.sh"
  write_configs
  old_team=$(episodes_flag "$old" "$episodes")
  new_team=$(episodes_flag "$new" "$episodes")
  # ms BIN CONFIG FLAG FIELD: "wall CPU" ms per episode of one case (wall as the binary
  # measured it; CPU of the whole process, from getrusage, divided by the episodes).
  ms() {
    python3 - "$@" <<'PY'
import json, resource, subprocess, sys
bin_, cfg, flag, field = sys.argv[1:]
before = resource.getrusage(resource.RUSAGE_CHILDREN)
out = subprocess.run([bin_, "bench", "--config", cfg, "--episodes", flag, "--json"],
                     check=True, capture_output=True, text=True).stdout
after = resource.getrusage(resource.RUSAGE_CHILDREN)
d = json.loads(out)
case = d if field == "1" else d["two_robots_300s"]
cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
print(case["ms_per_episode"], 1000 * cpu / case["episodes"])
PY
  }
  printf '%-5s %-7s %21s %21s %21s %21s %15s %15s\n' round order "old 1-robot wall/CPU" \
    "new 1-robot wall/CPU" "old 2-robot wall/CPU" "new 2-robot wall/CPU" "speed-up 1" "speed-up 2"
  for r in $(seq 1 "$rounds"); do
    if [ $((r % 2)) -eq 1 ]; then order="old new"; else order="new old"; fi
    for b in $order; do
      if [ "$b" = old ]; then
        read -r o1 c1 < <(ms "$old" "$tmp/single.toml" "$episodes" 1)
        read -r o2 c2 < <(ms "$old" "$tmp/team.toml" "$old_team" 2)
      else
        read -r n1 d1 < <(ms "$new" "$tmp/single.toml" "$episodes" 1)
        read -r n2 d2 < <(ms "$new" "$tmp/team.toml" "$new_team" 2)
      fi
    done
    awk -v r="$r" -v ord="${order/ /-}" -v o1="$o1" -v o2="$o2" -v n1="$n1" -v n2="$n2" \
      -v c1="$c1" -v c2="$c2" -v d1="$d1" -v d2="$d2" 'BEGIN {
      printf "%-5s %-7s %8.3f / %6.3f ms %8.3f / %6.3f ms %8.3f / %6.3f ms %8.3f / %6.3f ms %.3fx/%.3fx %.3fx/%.3fx\n",
        r, ord, o1, c1, n1, d1, o2, c2, n2, d2, o1 / n1, c1 / d1, o2 / n2, c2 / d2 }' | tee -a "$tmp/rounds"
  done
  med() { awk -v c="$1" -v k="$2" '{ split($c, v, "/"); gsub("x", "", v[k]); print v[k] }' "$tmp/rounds" | median; }
  echo "median speed-up (old time / new time), wall / CPU: 1-robot 240 s $(med 19 1)x / $(med 19 2)x, 2-robot 300 s $(med 20 1)x / $(med 20 2)x ($rounds rounds, $episodes episodes of each case per binary and round)"
else
  # run BIN OUT: wall and CPU seconds of one default reproduce.
  run() {
    rm -rf "$2"
    local t0 t1
    t0=$(date +%s.%N)
    /usr/bin/time -f '%U %S' -o "$tmp/cpu" "$1" reproduce --threads "$threads" --out "$2" >/dev/null 2>"$tmp/err" \
      || { cat "$tmp/err" >&2; exit 1; }
    t1=$(date +%s.%N)
    awk -v a="$t0" -v b="$t1" '{ printf "%.2f %.2f\n", b - a, $1 + $2 }' "$tmp/cpu"
  }
  [ -x /usr/bin/time ] || { echo "needs /usr/bin/time (Debian package time)" >&2; exit 1; }
  printf '%-6s %-9s %10s %10s %10s %10s %13s\n' round order "old wall" "new wall" "old CPU" "new CPU" "speed-up w/c"
  for r in $(seq 1 "$rounds"); do
    if [ $((r % 2)) -eq 1 ]; then order="old new"; else order="new old"; fi
    for b in $order; do
      bin=$old; [ "$b" = new ] && bin=$new
      run "$bin" "$tmp/$b" >"$tmp/$b.t"
    done
    read -r ow oc <"$tmp/old.t"
    read -r nw nc <"$tmp/new.t"
    awk -v r="$r" -v ord="${order/ /-}" -v ow="$ow" -v oc="$oc" -v nw="$nw" -v nc="$nc" 'BEGIN {
      printf "%-6s %-9s %8.2f s %8.2f s %8.2f s %8.2f s %.3fx/%.3fx\n", r, ord, ow, nw, oc, nc, ow / nw, oc / nc }' | tee -a "$tmp/rounds"
    if diff -r -q -x timing.csv -x provenance.jsonl "$tmp/old" "$tmp/new" >"$tmp/diff"; then
      echo "       outputs identical (all files but timing.csv and provenance.jsonl)"
    else
      echo "       OUTPUTS DIFFER:"; sed 's/^/       /' "$tmp/diff"
    fi
  done
  med() { awk -v k="$1" '{ split($11, v, "/"); gsub("x", "", v[k]); print v[k] }' "$tmp/rounds" | median; }
  echo "median speed-up (old time / new time), wall / CPU: $(med 1)x / $(med 2)x ($rounds rounds of the default reproduce on $threads threads)"
fi
