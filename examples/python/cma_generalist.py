"""Evolve a generalist with CMA-ES (the `cma` package) through atta's batched evaluator.

    pip install ./python cma
    python examples/python/cma_generalist.py [--iterations 40] [--popsize 16] [--trials 3]
        [--threads N] [--seed 1] [--config FILE] [--out best.genome]

Each iteration evaluates the whole population in Rust (atta.evaluate_population, all
threads), on fresh start conditions (seed + iteration), and CMA-ES minimises minus the mean
fitness. At the end the distribution mean is scored on 10 trials no iteration saw and
printed; `--out` writes it as a genome file for `atta evaluate` / `atta replay`.
"""

import argparse
import os
import time

import cma
import numpy as np

import atta


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--iterations", type=int, default=40)
    p.add_argument("--popsize", type=int, default=16)
    p.add_argument("--trials", type=int, default=3)
    p.add_argument("--sigma", type=float, default=0.5)
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--config", default=None, help="atta TOML configuration (default: built-in)")
    p.add_argument("--out", default=None, help="write the final mean genome here")
    a = p.parse_args()

    if a.out and os.path.exists(a.out):
        p.error(f"--out {a.out} exists; choose another file (results are never overwritten)")
    n = atta.genome_length(a.config)
    es = cma.CMAEvolutionStrategy(
        np.zeros(n), a.sigma, {"popsize": a.popsize, "seed": a.seed, "verbose": -9}
    )
    t0 = time.perf_counter()
    for it in range(a.iterations):
        x = np.array(es.ask())
        f = atta.evaluate_population(
            x, "generalist", trials=a.trials, seed=a.seed * 1_000_003 + it,
            config=a.config, threads=a.threads,
        ).mean(axis=1)
        es.tell(list(x), list(-f))
        print(f"iteration {it + 1:3d}: best {f.max():.2f}  mean {f.mean():.2f} objects in the nest")
    mean = np.asarray(es.result.xfavorite)
    final = atta.evaluate(mean, "generalist", trials=10, seed=a.seed + 99_991, config=a.config)
    elapsed = time.perf_counter() - t0
    evaluations = a.iterations * a.popsize * a.trials
    print(
        f"CMA-ES reached a mean of {final.mean():.2f} objects in the nest over 10 fresh trials "
        f"({evaluations} evaluations in {elapsed:.1f} s)"
    )
    if a.out:  # temp file + rename: never a half-written genome
        tmp = f"{a.out}.tmp-{os.getpid()}"
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write("# CMA-ES generalist (examples/python/cma_generalist.py)\n")
            fh.write("".join(f"{v!r}\n" for v in mean.tolist()))
        os.replace(tmp, a.out)


if __name__ == "__main__":
    main()
