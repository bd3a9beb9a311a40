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
            rank 0 also spends the files' CPU time (1.8 ms per run) of the previous step
  writes  = 30 runs' files, WRITE_MS each (measured with the fsyncs of the file layer),
            written by min(30, T0) threads while the next step is evaluated
Post-evaluation (930 teams x 10 trials of 300 s, and 600 selection trials): two batches
(selection, team trials) over all R*T threads, plus the round trips (as implemented; the
first what-if row is the previous version, on rank 0's T threads only).

What-ifs (not implemented in atta; each row adds one to the previous):
  + replicated EA: every rank ranks and breeds itself (same RNG streams), so a step
    exchanges only fitnesses (N * 8 bytes, allgather: log2(R) latencies) instead of genomes
  + one batch per step: the three behaviours' generations as one batch of 9000 tasks,
    interleaved (100 steps instead of 300; rank 0 writes 90 runs' files per step)

Run: python3 docs/scaling-model.py
"""
import heapq
import math
import random

BEHAVIOURS = {"generalist": (1.25, 0.15), "dropper": (0.42, 0.30), "collector": (0.29, 0.10)}  # ms, CV
RUNS, POP, GENS = 30, 100, 100
N = RUNS * POP
TASK_BYTES = 8 * (5 + 194)
ABSORB_MS = 0.16
# One run's generation: 3 atomic files (best genome, checkpoint, population; each fsync of
# the file and of its folder) and 3 fsynced appends (generations.csv, history.bin,
# timing.csv) = 9 syncs (counted with strace), plus 1.8 ms of CPU. WRITE_MS =
# WRITE_CPU_MS + SYNCS * sync latency; 0.25 ms per sync is about what the 3.8 ms measured
# on this disk on a quiet machine implies; under load it measured 40-66 ms (performance.md).
SYNCS, WRITE_CPU_MS = 9, 1.8
SYNC_MS = 0.25
ENCODE_MS_PER_TASK = 0.36 / 3000
TRIAL_MS, TRIALS = 2.83, 930 * 10
SELECTION_MS, SELECTIONS = 0.5, 600
POSTEVAL_MS_1CORE = TRIALS * TRIAL_MS + SELECTIONS * SELECTION_MS


def lognormal(mean, cv):
    s2 = math.log(1 + cv * cv)
    return random.lognormvariate(math.log(mean) - s2 / 2, math.sqrt(s2))


def makespan(costs, threads):
    free = [0.0] * threads
    for c in costs:
        heapq.heappush(free, heapq.heappop(free) + c)
    return max(free)


def compute_ms(behaviours, ranks, threads, samples=8):
    """Slowest rank's evaluation of one step of `behaviours` (each N tasks). The split
    gives rank 0 fewer tasks by the files' CPU time it also spends (atta's split follows
    measured speeds, which include that)."""
    total = 0.0
    for _ in range(samples):
        # one batch of several behaviours interleaves them (a contiguous split would give
        # rank 0 all the expensive generalist tasks)
        costs = [lognormal(m, cv) for _ in range(N) for m, cv in behaviours]
        writes = [WRITE_CPU_MS] * (RUNS * len(behaviours))
        mean = sum(costs) / len(costs)
        n = len(costs)
        extra = sum(writes) / mean  # rank 0's file work in tasks
        share = (n + extra) / ranks
        first = max(0, round(share - extra)) if ranks > 1 else n
        b = [0, first] + [round(first + (n - first) * k / (ranks - 1)) for k in range(1, ranks)]
        total += max(
            makespan((writes if k == 0 else []) + costs[b[k]:b[k + 1]], threads)
            for k in range(ranks)
        )
    return total / samples


def posteval_ms(ranks, threads, distributed, latency_us):
    if not distributed:
        return POSTEVAL_MS_1CORE / threads
    cores = ranks * threads
    per = [lognormal(TRIAL_MS, 0.1) for _ in range(TRIALS)] + [SELECTION_MS] * SELECTIONS
    split = [round(len(per) * k / ranks) for k in range(ranks + 1)]
    span = max(makespan(per[split[k]:split[k + 1]], threads) for k in range(ranks))
    genomes = 90 * TASK_BYTES * (ranks - 1) / 11.0e6  # ms at InfiniBand speed; tiny either way
    return span + genomes + 4 * latency_us / 1000 + 0 * cores


def study_s(ranks, threads, gbytes_per_s, latency_us, post=True, replicated=False,
            one_batch=False, sync_ms=SYNC_MS):
    random.seed(1)
    write_ms = WRITE_CPU_MS + SYNCS * sync_ms
    groups = [list(BEHAVIOURS.values())] if one_batch else [[b] for b in BEHAVIOURS.values()]
    t = 0.0
    for behaviours in groups:
        n = N * len(behaviours)
        runs = RUNS * len(behaviours)
        if replicated:
            # allgather of the fitnesses: every rank receives n * 8 bytes
            send = n * 8 / (gbytes_per_s * 1e6) + math.ceil(math.log2(max(ranks, 2))) * latency_us / 1000
        else:
            sent = n * (ranks - 1) / ranks
            send = sent * ENCODE_MS_PER_TASK + sent * TASK_BYTES / (gbytes_per_s * 1e6) + 2 * latency_us / 1000
        absorb = math.ceil(runs / threads) * ABSORB_MS
        writes = math.ceil(runs / min(runs, threads)) * write_ms
        t += GENS * (absorb + send + max(compute_ms(behaviours, ranks, threads), writes))
    return (t + posteval_ms(ranks, threads, post, latency_us)) / 1000


one = (sum(RUNS * POP * GENS * m for m, _ in BEHAVIOURS.values()) + POSTEVAL_MS_1CORE) / 1000
print(f"1 core: {one:.0f} s")
NETS = [("10 GbE", 1.1, 30), ("100 Gb/s IB", 11.0, 2)]
print("as implemented:")
for ranks, threads in [(2, 32), (4, 16), (16, 32), (32, 16), (512, 1)]:
    for net, bw, lat in NETS:
        s = study_s(ranks, threads, bw, lat)
        cores = ranks * threads
        print(f"{cores:4d} cores = {ranks:3d} ranks x {threads:2d} threads, {net:11s}: "
              f"{s:6.1f} s, speed-up {one / s:6.1f}, efficiency {100 * one / s / cores:5.1f} %")
WHAT_IFS = [
    ("post-evaluation on rank 0", {"post": False}),
    ("as implemented", {}),
    ("+ replicated EA", {"post": True, "replicated": True}),
    ("+ one batch per step", {"post": True, "replicated": True, "one_batch": True}),
]
print("what-ifs, 512 cores = 16 ranks x 32 threads (each row adds one):")
for label, kw in WHAT_IFS:
    for net, bw, lat in NETS:
        s = study_s(16, 32, bw, lat, **kw)
        print(f"  {label:30s} {net:11s}: {s:6.2f} s, speed-up {one / s:6.1f}, "
              f"efficiency {100 * one / s / 512:5.1f} %")
print("file syncs: efficiency on InfiniBand by sync latency (write per run-generation)")
for sync in [0.25, 2.0, 7.0]:
    for ranks, threads in [(2, 32), (16, 32)]:
        row = []
        for label, kw in WHAT_IFS:
            s = study_s(ranks, threads, 11.0, 2, sync_ms=sync, **kw)
            row.append(f"{100 * one / s / (ranks * threads):5.1f} %")
        print(f"  sync {sync:4.2f} ms ({WRITE_CPU_MS + SYNCS * sync:4.1f} ms), {ranks * threads:3d} cores "
              f"= {ranks:2d} x {threads}: " + ", ".join(row))
