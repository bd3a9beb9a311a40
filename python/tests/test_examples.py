"""The CMA-ES example runs and prints what it reached (the PPO one needs torch: not here)."""

import re
import subprocess
import sys

import numpy as np

import atta
from conftest import REPO


def test_cma_es_example_prints_the_score_of_the_genome_it_writes(short_config, tmp_path):
    out = tmp_path / "best.genome"
    script = REPO / "examples" / "python" / "cma_generalist.py"
    args = ["--iterations", "3", "--popsize", "6", "--trials", "2", "--seed", "3",
            "--config", short_config, "--out", out, "--threads", "2"]
    run = subprocess.run([sys.executable, str(script), *map(str, args)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert len(re.findall(r"^iteration +\d+: best", run.stdout, re.M)) == 3
    m = re.search(r"CMA-ES reached a mean of ([0-9.]+) objects", run.stdout)
    assert m, run.stdout
    genes = atta.load_genome(out)
    again = atta.evaluate(genes, "generalist", trials=10, seed=3 + 99_991, config=short_config)
    assert f"{again.mean():.2f}" == m.group(1)
    assert np.all(np.isfinite(genes)) and genes.std() > 0
    # A second run refuses to overwrite the genome it wrote.
    again = subprocess.run([sys.executable, str(script), *map(str, args)],
                           capture_output=True, text=True)
    assert again.returncode == 2 and "exists" in again.stderr
    assert np.array_equal(atta.load_genome(out), genes)
