#!/usr/bin/env python3
"""Estimate of how an `atta reproduce --runs 30 --mpi` study scales (docs/performance.md).

Inputs are measured on the 2-core CI machine (see docs/performance.md, "Distributed
evaluation"); the network figures are typical values, not measurements. Per lockstep step
(one generation of the 30 runs of a behaviour, N = 3000 tasks):

  step = absorb + send + max(compute, file writes)
  absorb  = ceil(30 / T0) * 0.16 ms       rank 0 ranks and breeds the 30 runs (parallel over runs)
  send    = encode + bytes / bandwidth    rank 0 sends N*(R-1)/R tasks of 1592 bytes
  compute = simulated: N costs drawn from a log-normal with the measured mean and CV, split
            evenly over R ranks, each rank scheduling its tasks over T threads (as rayon does);
            rank 0 also spends 1.8 ms of CPU per run on the previous step's files
  writes  = 30 runs' files, 4 ms each (1.8 ms CPU), written by min(30, T0) threads while the
            next step is evaluated
Post-evaluation (930 teams x 10 trials of 300 s, and 600 selection trials) runs on rank 0's
T threads only. Run: python3 docs/scaling-model.py
"""
import heapq
import math
import random

random.seed(1)
BEHAVIOURS = {"generalist": (1.25, 0.15), "dropper": (0.42, 0.30), "collector": (0.29, 0.10)}  # ms, CV
RUNS, POP, GENS = 30, 100, 100
N = RUNS * POP
TASK_BYTES = 8 * (5 + 194)
ABSORB_MS = 0.16
WRITE_MS, WRITE_CPU_MS = 4.0, 1.8
ENCODE_MS_PER_TASK = 0.36 / 3000
POSTEVAL_MS_1CORE = 930 * 10 * 2.83 + 600 * 0.5


def lognormal(mean, cv):
    s2 = math.log(1 + cv * cv)
    return random.lognormvariate(math.log(mean) - s2 / 2, math.sqrt(s2))


def makespan(costs, threads):
    free = [0.0] * threads
    for c in costs:
        heapq.heappush(free, heapq.heappop(free) + c)
    return max(free)


def compute_ms(mean, cv, ranks, threads, samples=40):
    total = 0.0
    for _ in range(samples):
        costs = [lognormal(mean, cv) for _ in range(N)]
        b = [round(N * k / ranks) for k in range(ranks + 1)]
        writes = [WRITE_CPU_MS] * RUNS  # rank 0 also spends CPU on the previous step's files
        total += max(
            makespan((writes if k == 0 else []) + costs[b[k]:b[k + 1]], threads)
            for k in range(ranks)
        )
    return total / samples


def study_s(ranks, threads, gbytes_per_s, latency_us):
    t = 0.0
    for mean, cv in BEHAVIOURS.values():
        sent = N * (ranks - 1) / ranks
        send = sent * ENCODE_MS_PER_TASK + sent * TASK_BYTES / (gbytes_per_s * 1e6) + 2 * latency_us / 1000
        absorb = math.ceil(RUNS / threads) * ABSORB_MS
        writes = math.ceil(RUNS / min(RUNS, threads)) * WRITE_MS
        t += GENS * (absorb + send + max(compute_ms(mean, cv, ranks, threads), writes))
    return (t + POSTEVAL_MS_1CORE / threads) / 1000


one = (sum(RUNS * POP * GENS * m for m, _ in BEHAVIOURS.values()) + POSTEVAL_MS_1CORE) / 1000
print(f"1 core: {one:.0f} s")
for ranks, threads in [(2, 32), (4, 16), (16, 32), (32, 16), (512, 1)]:
    for net, bw, lat in [("10 GbE", 1.1, 30), ("100 Gb/s IB", 11.0, 2)]:
        s = study_s(ranks, threads, bw, lat)
        cores = ranks * threads
        print(f"{cores:4d} cores = {ranks:3d} ranks x {threads:2d} threads, {net:11s}: "
              f"{s:6.1f} s, speed-up {one / s:6.1f}, efficiency {100 * one / s / cores:5.1f} %")
