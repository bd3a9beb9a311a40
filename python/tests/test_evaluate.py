"""The evaluator against the CLI, and the study reader."""

import json
import os
import subprocess
import shutil
import warnings

import numpy as np
import pytest

import atta
from conftest import BEHAVIOURS, run_cli


def scoring_genomes(behaviour, count, trials=4):
    """The first `count` of a fixed random stream of genomes that score something."""
    rng = np.random.default_rng(0)
    found = []
    for _ in range(300):
        g = rng.uniform(-1, 1, atta.genome_length())
        if atta.evaluate(g, behaviour, trials=trials).sum() > 0:
            found.append(g)
            if len(found) == count:
                return np.array(found)
    raise AssertionError(f"no scoring {behaviour} genome among 300 random ones")


def cli_scores(atta_bin, path, behaviour, *extra):
    out = run_cli(atta_bin, "evaluate", "--genome", path, "--behaviour", behaviour, *extra)
    rows = [l.split(",") for l in out.splitlines() if l and not l.startswith(("#", "trial"))]
    return np.array([float(f) for _, f in rows])


@pytest.mark.parametrize("behaviour", ["dropper", "generalist"])
def test_evaluate_equals_the_cli_bit_for_bit(atta_bin, tmp_path, behaviour):
    g = scoring_genomes(behaviour, 1)[0]
    path = tmp_path / "g.genome"
    path.write_text("# test genome\n" + "\n".join(repr(float(v)) for v in g) + "\n")
    assert np.array_equal(atta.load_genome(path), g)
    ours = atta.evaluate(g, behaviour, trials=4)
    theirs = cli_scores(atta_bin, path, behaviour, "--trials", 4)
    assert ours.sum() > 0
    assert ours.tobytes() == theirs.tobytes()
    # Another seed through the configuration, as the CLI takes it.
    cfg = tmp_path / "seed.toml"
    cfg.write_text("[study]\nseed = 77\n")
    ours = atta.evaluate(g, behaviour, trials=3, config=cfg)
    assert ours.tobytes() == cli_scores(atta_bin, path, behaviour, "--trials", 3, "--config", cfg).tobytes()
    assert np.array_equal(ours, atta.evaluate(g, behaviour, trials=3, seed=77))


def test_the_batched_evaluator_equals_single_evaluations_on_any_thread_count():
    genomes = np.vstack([scoring_genomes("dropper", 3), np.zeros((1, atta.genome_length()))])
    one = atta.evaluate_population(genomes, "dropper", trials=3, seed=5, threads=1)
    two = atta.evaluate_population(genomes[::-1], "dropper", trials=3, seed=5, threads=2)
    assert one.shape == (4, 3)
    assert np.array_equal(one, two[::-1])
    for g, row in zip(genomes, one):
        assert np.array_equal(atta.evaluate(g, "dropper", trials=3, seed=5), row)
    assert one[:3].sum() > 0


def test_evaluator_bad_input(tmp_path):
    n = atta.genome_length()
    with pytest.raises(ValueError, match=f"needs {n}"):
        atta.evaluate(np.zeros(n - 1), "generalist")
    g = np.zeros(n)
    g[3] = np.nan
    with pytest.raises(ValueError, match="gene 3 of genome 0 is not finite"):
        atta.evaluate(g, "generalist")
    with pytest.raises(ValueError, match="trials"):
        atta.evaluate(np.zeros(n), "generalist", trials=0)
    p = tmp_path / "short.genome"
    p.write_text("0.5\n")
    with pytest.raises(ValueError, match=r"short\.genome is not a valid"):
        atta.load_genome(p)


@pytest.fixture(scope="module")
def tiny_study(atta_bin, tiny_study_config, tmp_path_factory):
    """A finished tiny study (3 behaviours x 2 runs x 2 generations), shared: tests that
    change files work on a copy."""
    out = tmp_path_factory.mktemp("study") / "study"
    run_cli(atta_bin, "reproduce", "--config", tiny_study_config, "--out", out, "--threads", 1)
    return out


def copy_of(study, tmp_path):
    dst = tmp_path / "copy"
    shutil.copytree(study, dst)
    return dst


def generations_csv(study, behaviour, run):
    return study / "evolution" / behaviour / f"run-{run}" / "generations.csv"


def test_load_study_returns_the_study_tables(tiny_study, tmp_path):
    out = tiny_study
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = atta.load_study(out)
    assert s.seed == 4
    # 3 behaviours x 2 runs x 2 generations.
    assert len(s.generations) == 12
    assert list(s.generations.columns) == ["behaviour", "run", *atta.GENERATION_COLUMNS]
    summary = json.loads((out / "summary.json").read_text())
    for ev in summary["evolution"]:
        rows = s.generations[s.generations.behaviour == ev["behaviour"]]
        final = rows[rows.generation == rows.generation.max()].sort_values("run")
        assert list(final.best) == ev["final_best"]
    # Every run's rows are its generations.csv, value for value.
    for (behaviour, run), rows in s.generations.groupby(["behaviour", "run"]):
        text = generations_csv(out, behaviour, run).read_text().splitlines()
        assert text[0] == ",".join(atta.GENERATION_COLUMNS)
        expected = [[float(v) for v in line.split(",")] for line in text[1:]]
        got = rows[list(atta.GENERATION_COLUMNS)].astype(float).values.tolist()
        assert got == expected, (behaviour, run)
    # Teams G1, G2 and D1+C1 .. D2+C2, 3 trials each.
    assert len(s.scores) == 6 * 3 and set(s.scores.team) >= {"G1", "D2+C1"}
    assert set(s.selection.behaviour) == {"dropper", "collector"}
    with pytest.raises(ValueError, match="not a study folder"):
        atta.load_study(tmp_path)


def test_an_edited_generations_csv_is_named_and_the_sealed_history_is_used(tiny_study, tmp_path):
    study = copy_of(tiny_study, tmp_path)
    before = atta.load_study(study).generations
    path = generations_csv(study, "dropper", 2)
    lines = path.read_text().splitlines()
    fields = lines[2].split(",")
    fields[1] = "99"  # the best fitness of generation 1, edited
    lines[2] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    with pytest.warns(UserWarning, match=r"dropper/run-2/generations\.csv was changed after the run wrote it") as w:
        after = atta.load_study(study).generations
    assert len(w) == 1 and "history.bin" in str(w[0].message)
    # The data is what atta wrote (from history.bin), not the edit.
    assert after.equals(before)
    assert 99 not in list(after.best)
    # With the sealed copy changed too, nothing is trusted: an error naming the file.
    (path.parent / "history.bin").write_bytes(b"atta history v1\n")
    with pytest.raises(ValueError, match=r"dropper/run-2/generations\.csv was changed after the run wrote it"):
        atta.load_study(study)


def test_a_study_in_progress_loads_its_committed_generations(atta_bin, tiny_study_config, tmp_path):
    # A study stopped (like kill -9) in the middle of a run's evolution: the first stop
    # point, file operation by file operation, that leaves a run with one of its two
    # generations committed.
    env = dict(os.environ, ATTA_NO_FSYNC="1")
    for n in range(150, 600, 10):
        out = tmp_path / f"stopped-{n}"
        env["ATTA_FAILPOINT"] = str(n)
        p = subprocess.run(
            [str(atta_bin), "reproduce", "--config", str(tiny_study_config), "--out", str(out), "--threads", "1"],
            env=env, capture_output=True,
        )
        assert p.returncode == 86, p.stderr
        committed = {
            (cp.parent.parent.name, int(cp.parent.name[4:])): json.loads(cp.read_text())["next_generation"]
            for cp in out.glob("evolution/*/run-*/checkpoint.json")
        }
        if 1 in committed.values():
            break
    else:
        raise AssertionError("no stop point left a run half done")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = atta.load_study(out)
    assert s.scores is None and s.selection is None
    got = {k: len(rows) for k, rows in s.generations.groupby(["behaviour", "run"])}
    # Runs not started are left out; the others have their committed generations.
    assert got == {k: n for k, n in committed.items() if n > 0}
    for (behaviour, run), rows in s.generations.groupby(["behaviour", "run"]):
        text = generations_csv(out, behaviour, run).read_text().splitlines()
        expected = [[float(v) for v in line.split(",")] for line in text[1 : 1 + len(rows)]]
        assert rows[list(atta.GENERATION_COLUMNS)].astype(float).values.tolist() == expected


def test_the_trajectory_csv_names_the_inputs_as_the_observation(atta_bin, short_config, tmp_path):
    genome = tmp_path / "z.genome"
    genome.write_text("0.05\n" * atta.genome_length())
    page = tmp_path / "p.html"
    run_cli(atta_bin, "replay", "--genome", genome, "--behaviour", "dropper", "--config", short_config, "--out", page)
    header = (tmp_path / "p.csv").read_text().splitlines()[0].split(",")
    assert header[9:30] == list(atta.OBSERVATION_NAMES)
    assert header[30:] == ["y1", "y2"]
    assert (tmp_path / "p.objects.csv").read_text().startswith("time_s,object,x_m,y_m,held_by\n")


def test_load_trajectory_reads_both_files_consistently(atta_bin, tiny_study, tmp_path):
    # The first trial of the study's teams in which a robot carries an object.
    best = "evolution/{}/run-{}/best/gen-0001.genome"
    teams = {  # team -> genome of robot 0 (starts in the nest), robot 1 (in the source)
        "G1": ("generalist", 1, "generalist", 1),
        "G2": ("generalist", 2, "generalist", 2),
        "D1+C1": ("collector", 1, "dropper", 1),
        "D2+C2": ("collector", 2, "dropper", 2),
    }
    for team, (r0, k0, r1, k1) in teams.items():
        for trial in range(3):
            page = tmp_path / f"{team}-{trial}.html"
            run_cli(atta_bin, "replay", "--study", tiny_study, "--team", team, "--trial", trial, "--out", page)
            t = atta.load_trajectory(page)
            if (t.robots.held_object >= 0).any():
                break
        else:
            continue
        break
    else:
        raise AssertionError("no replayed trial of the tiny study carries an object")
    times = sorted(t.robots.time_s.unique())
    assert len(t.robots) == 2 * len(times) and set(t.robots.robot) == {0, 1}
    last = t.robots.time_s == times[-1]
    assert t.robots.loc[~last, ["y1", "y2"]].notna().all().all()
    assert t.robots.loc[last, ["y1", "y2"]].isna().all().all()
    # y1, y2 are what each robot's network answers to the inputs in the file.
    for robot, (role, run) in enumerate([(r0, k0), (r1, k1)]):
        net = atta.Network(atta.load_genome(tiny_study / best.format(role, run)))
        rows = t.robots[~last & (t.robots.robot == robot)]
        y = net(rows[list(atta.OBSERVATION_NAMES)].to_numpy())
        assert np.array_equal(y, rows[["y1", "y2"]].to_numpy()), (team, robot)
    # Every object at every time; a held object is held by the robot that says so.
    full = t.objects_at_every_time()
    n = t.objects.object.nunique()
    assert len(full) == n * len(times) and not full.isna().any().any()
    holders = full[full.held_by >= 0]
    assert len(holders) > 0
    for _, o in holders.iterrows():
        r = t.robots[(t.robots.time_s == o.time_s) & (t.robots.robot == o.held_by)]
        assert r.held_object.tolist() == [o.object]
    assert len(t.robots[t.robots.held_object >= 0]) == len(holders)


def test_load_study_names_the_coevolved_populations(atta_bin, tmp_path):
    cfg = tmp_path / "coevolution.toml"
    cfg.write_text(
        "[evolution]\npopulation = 4\ngenerations = 2\n\n[study]\nseed = 4\nruns = 1\n"
        + BEHAVIOURS.format(g=5.0, d=5.0, c=5.0)
        + "\n[posteval]\ntime = 5.0\ntrials = 2\nselection_trials = 1\n"
        + "\n[coevolution]\nenabled = true\neval_time = 5.0\n"
    )
    out = tmp_path / "study"
    run_cli(atta_bin, "reproduce", "--config", cfg, "--out", out, "--threads", 1)
    s = atta.load_study(out)
    # 5 kinds of run x 1 run x 2 generations.
    assert len(s.generations) == 10
    assert set(s.generations.behaviour) == {
        "generalist", "dropper", "collector", "coevolved-dropper", "coevolved-collector"
    }
    rows = s.generations[s.generations.behaviour == "coevolved-collector"]
    text = generations_csv(out, "coevolved-collector", 1).read_text().splitlines()
    expected = [[float(v) for v in line.split(",")] for line in text[1:]]
    assert rows[list(atta.GENERATION_COLUMNS)].astype(float).values.tolist() == expected
    assert "P1" in set(s.scores.team)
