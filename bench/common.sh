# Shared by bench/compare.sh and bench/instructions.sh (source it; not a command).
#
# `atta bench` runs both cases; to measure one case alone, a configuration shortens the
# other case to a single control step: "$tmp/single.toml" (the 2-robot trial lasts 0.1 s)
# and "$tmp/team.toml" (the 1-robot episode lasts 0.1 s). Both cases then run the same
# episodes (seeds, controllers) whatever the binary, as long as the episode counts match:
# binaries before the fix of `--episodes` ran only ⌈N/3⌉ two-robot trials, so
# `episodes_flag BIN N` gives the `--episodes` value that runs N two-robot trials on BIN.

write_configs() {
  printf '[posteval]\ntime = 0.1\n' >"$tmp/single.toml"
  cat >"$tmp/team.toml" <<'TOML'
[generalist]
eval_time = 0.1
robot_start = ["nest", "cache"]
objects = 7
object_start = "source"
fitness_area = "nest"
TOML
}

# episodes_flag BIN N: the `--episodes` value that makes BIN run N two-robot trials.
episodes_flag() {
  local n
  n=$("$1" bench --config "$tmp/team.toml" --episodes 3 | awk 'NR == 3 { print $2 }')
  if [ "$n" = 1 ]; then echo $(($2 * 3)); else echo "$2"; fi
}
