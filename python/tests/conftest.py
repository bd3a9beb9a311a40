"""Shared fixtures: the `atta` binary (for comparisons with the CLI) and short configs."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]

BEHAVIOURS = """
[generalist]
eval_time = {g}
robot_start = ["nest", "cache"]
objects = 7
object_start = "source"
fitness_area = "nest"

[dropper]
eval_time = {d}
robot_start = ["source"]
objects = 7
object_start = "source"
fitness_area = "cache"

[collector]
eval_time = {c}
robot_start = ["nest", "cache"]
objects = 7
object_start = "cache"
fitness_area = "nest"
"""


@pytest.fixture(scope="session")
def atta_bin() -> pathlib.Path:
    """The release `atta` binary (ATTA_BIN, or target/release/atta of this repository,
    built by `cargo build --release`)."""
    path = pathlib.Path(os.environ.get("ATTA_BIN", REPO / "target" / "release" / "atta"))
    assert path.is_file(), f"{path} missing: run `cargo build --release` first (or set ATTA_BIN)"
    return path


def run_cli(atta_bin, *args) -> str:
    out = subprocess.run([str(atta_bin), *map(str, args)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.fixture(scope="session")
def short_config(tmp_path_factory) -> pathlib.Path:
    """Episodes of 2 s (generalist), 3 s (dropper, collector) and 2.5 s (teams)."""
    p = tmp_path_factory.mktemp("cfg") / "short.toml"
    p.write_text(BEHAVIOURS.format(g=2.0, d=3.0, c=3.0) + "\n[posteval]\ntime = 2.5\n")
    return p


@pytest.fixture(scope="session")
def tiny_study_config(tmp_path_factory) -> pathlib.Path:
    p = tmp_path_factory.mktemp("cfg") / "tiny.toml"
    p.write_text(
        "[evolution]\npopulation = 6\ngenerations = 2\n\n[study]\nseed = 4\nruns = 2\n"
        + BEHAVIOURS.format(g=10.0, d=10.0, c=10.0)
        + "\n[posteval]\ntime = 10.0\ntrials = 3\nselection_trials = 2\n"
    )
    return p
