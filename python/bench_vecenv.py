"""Environment steps per second: atta.VecEnv against gymnasium's SyncVectorEnv over
atta.ForagingEnv, for n = 1, 64, 1024 worlds (generalist setup, random actions).

    python python/bench_vecenv.py [--seconds 2] [--threads N] [--sizes 1 64 1024] [--json]

Each case steps for about `--seconds` after a short warm-up; actions are drawn once per
case (a table of 16 action batches cycled), so the time is the environments' alone.
Prints a Markdown table (or JSON with --json): steps per wall-clock second, and per CPU
second used by this process (all its threads), which is less affected by other load.
Wall-clock numbers are only meaningful on a quiet machine.
"""

import argparse
import json
import os
import platform
import time

import gymnasium as gym
import numpy as np

import atta


def steps_per_second(step, actions, seconds):
    """(steps per wall-clock second, steps per CPU second of this process)."""
    for k in range(3):  # warm-up
        step(actions[k % len(actions)])
    done, t0, c0 = 0, time.perf_counter(), time.process_time()
    while True:
        for a in actions:
            step(a)
        done += len(actions)
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds:
            return done / elapsed, done / (time.process_time() - c0)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=2.0)
    p.add_argument("--threads", type=int, default=os.cpu_count())
    p.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024])
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    rng = np.random.default_rng(0)
    rows = []
    for n in args.sizes:
        actions = [rng.uniform(-1, 1, (n, 2)).astype(np.float32) for _ in range(16)]
        vec = atta.VecEnv(n, "generalist", threads=args.threads)
        vec.reset(seed=0)
        fast, fast_cpu = (n * x for x in steps_per_second(vec.step, actions, args.seconds))
        sync = gym.vector.SyncVectorEnv([lambda: atta.ForagingEnv("generalist") for _ in range(n)])
        sync.reset(seed=0)
        slow, slow_cpu = (n * x for x in steps_per_second(sync.step, actions, args.seconds))
        rows.append({
            "n": n,
            "vecenv_steps_per_s": fast,
            "vecenv_steps_per_cpu_s": fast_cpu,
            "sync_vector_env_steps_per_s": slow,
            "sync_vector_env_steps_per_cpu_s": slow_cpu,
        })
    info = {
        "threads": vec.threads,
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "results": rows,
    }
    if args.json:
        print(json.dumps(info, indent=2))
        return
    print(f"atta.VecEnv ({vec.threads} threads) vs gymnasium SyncVectorEnv(ForagingEnv), "
          f"{os.cpu_count()} CPUs, load average {info['load_average']}")
    print("| n | VecEnv env-steps/s | (per CPU-s) | SyncVectorEnv env-steps/s | (per CPU-s) | speed-up |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        f, s = r["vecenv_steps_per_s"], r["sync_vector_env_steps_per_s"]
        fc, sc = r["vecenv_steps_per_cpu_s"], r["sync_vector_env_steps_per_cpu_s"]
        print(f"| {r['n']} | {f:,.0f} | {fc:,.0f} | {s:,.0f} | {sc:,.0f} | {f / s:,.1f}x |")


if __name__ == "__main__":
    main()
