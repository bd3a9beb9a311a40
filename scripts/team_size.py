#!/usr/bin/env python3
"""Score per robot against team size, over one study's genomes (docs/swarms.md).

For every team size N and every run i of the study it scores, with `atta team`, the
generalist team Gi x N and the in-order specialist team Di x N/2 + Ci x N/2 (the same
trials as the study's post-evaluation), in one of two arenas:

  fixed    the study's arena and objects (density grows with N: interference);
  density  the arena widened with the team (world.width = W0 * N / 2, the lights spread
           over the nest wall the same way) and objects = M0 * N / 2 (constant density).

Writes OUT/team_size.csv (one row per team), OUT/team_size.md (the table) and
OUT/team_size.svg (score per robot against team size, one line per kind and arena).
Python standard library only; `atta` from --atta (default: target/release/atta).
"""

import argparse
import csv
import math
import os
import subprocess
import sys
import tomllib


def run_team(atta, study, team, out_csv, threads, sets, objects):
    cmd = [atta, "team", "--study", study, "--team", team, "--out", out_csv, "--force",
           "--threads", str(threads)]
    if objects is not None:
        cmd += ["--objects", str(objects)]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(out_csv) as f:
        scores = [float(r["score"]) for r in csv.DictReader(f)]
    return sum(scores) / len(scores)


def mann_whitney(a, b):
    """Two-sided Mann-Whitney U of a against b (normal approximation with tie and
    continuity correction, as atta's summaries) and Vargha-Delaney A12 of a over b."""
    n1, n2 = len(a), len(b)
    pooled = sorted((v, i) for i, v in enumerate(a + b))
    ranks = [0.0] * (n1 + n2)
    i, ties = 0, 0.0
    while i < len(pooled):
        j = i
        while j + 1 < len(pooled) and pooled[j + 1][0] == pooled[i][0]:
            j += 1
        for k in range(i, j + 1):
            ranks[pooled[k][1]] = (i + j) / 2 + 1
        t = j - i + 1
        ties += t ** 3 - t
        i = j + 1
    u = sum(ranks[:n1]) - n1 * (n1 + 1) / 2
    n = n1 + n2
    var = n1 * n2 / 12 * ((n + 1) - ties / (n * (n - 1)))
    z = 0.0 if var == 0 else max(0.0, abs(u - n1 * n2 / 2) - 0.5) / math.sqrt(var)
    p = math.erfc(abs(z) / math.sqrt(2))
    return u, p, u / (n1 * n2)


def write_table(rows, out, arenas, sizes):
    lines = ["| arena | N | objects | G teams: mean of team means (min–max) | G per robot | "
             "D+C teams: mean (min–max) | D+C per robot | A12 (G over D+C) | Mann–Whitney p |",
             "|---|---|---|---|---|---|---|---|---|"]
    for arena in arenas:
        for n in sizes:
            sel = lambda k: [r["mean"] for r in rows
                             if r["arena"] == arena and r["size"] == n and r["kind"] == k]
            g, dc = sel("generalist"), sel("in-order")
            if not g:
                continue
            objs = next(r["objects"] for r in rows if r["arena"] == arena and r["size"] == n)
            m = lambda v: sum(v) / len(v)
            _, p, a12 = mann_whitney(g, dc)
            lines.append(f"| {arena} | {n} | {objs} | {m(g):.2f} ({min(g):.1f}–{max(g):.1f}) | "
                         f"{m(g) / n:.3f} | {m(dc):.2f} ({min(dc):.1f}–{max(dc):.1f}) | "
                         f"{m(dc) / n:.3f} | {a12:.2f} | {p:.3f} |")
    with open(os.path.join(out, "team_size.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def svg(rows, path):
    """A small line chart: mean over runs of the score per robot, per kind and arena."""
    W, H, L, R, T, B = 640, 400, 70, 170, 30, 50
    sizes = sorted({r["size"] for r in rows})
    series = {}
    for r in rows:
        series.setdefault((r["arena"], r["kind"]), {}).setdefault(r["size"], []).append(
            r["per_robot"])
    ymax = max(max(sum(v) / len(v) for v in s.values()) for s in series.values())
    ymax = max(0.5, math.ceil(ymax * 10) / 10)
    lx = lambda n: L + (W - L - R) * (math.log2(n) - math.log2(sizes[0])) / max(
        1e-9, math.log2(sizes[-1]) - math.log2(sizes[0]))
    ly = lambda v: H - B - (H - T - B) * v / ymax
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" '
           f'viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">',
           f'<rect width="{W}" height="{H}" fill="white"/>',
           f'<line x1="{L}" y1="{H-B}" x2="{W-R}" y2="{H-B}" stroke="black"/>',
           f'<line x1="{L}" y1="{T}" x2="{L}" y2="{H-B}" stroke="black"/>']
    for n in sizes:
        out.append(f'<text x="{lx(n):.1f}" y="{H-B+18}" text-anchor="middle">{n}</text>')
    for k in range(6):
        v = ymax * k / 5
        out.append(f'<text x="{L-6}" y="{ly(v)+4:.1f}" text-anchor="end">{v:.2f}</text>')
        out.append(f'<line x1="{L}" y1="{ly(v):.1f}" x2="{W-R}" y2="{ly(v):.1f}" '
                   'stroke="#ddd"/>')
    out.append(f'<text x="{(L+W-R)/2}" y="{H-10}" text-anchor="middle">team size '
               '(robots)</text>')
    out.append(f'<text x="16" y="{(T+H-B)/2}" text-anchor="middle" '
               f'transform="rotate(-90 16 {(T+H-B)/2})">objects in the nest per robot '
               '(mean over runs)</text>')
    colours = {"generalist": "#1f77b4", "in-order": "#d62728"}
    for i, ((arena, kind), pts) in enumerate(sorted(series.items())):
        dash = "" if arena == "fixed" else ' stroke-dasharray="6 4"'
        xs = sorted(pts)
        d = " ".join(f"{lx(n):.1f},{ly(sum(pts[n]) / len(pts[n])):.1f}" for n in xs)
        c = colours.get(kind, "black")
        out.append(f'<polyline points="{d}" fill="none" stroke="{c}" stroke-width="2"{dash}/>')
        for n in xs:
            out.append(f'<circle cx="{lx(n):.1f}" cy="{ly(sum(pts[n]) / len(pts[n])):.1f}" '
                       f'r="3" fill="{c}"/>')
        y = T + 10 + 20 * i
        out.append(f'<line x1="{W-R+10}" y1="{y}" x2="{W-R+35}" y2="{y}" stroke="{c}" '
                   f'stroke-width="2"{dash}/>')
        label = ("G" if kind == "generalist" else "D+C") + f", {arena} arena"
        out.append(f'<text x="{W-R+40}" y="{y+4}">{label}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--study", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--sizes", default="2,4,8,16,32")
    p.add_argument("--arenas", default="fixed,density")
    p.add_argument("--atta", default="target/release/atta")
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--table-only", action="store_true",
                   help="redo the table and figure from OUT/team_size.csv")
    a = p.parse_args()
    if a.table_only:
        with open(os.path.join(a.out, "team_size.csv")) as f:
            rows = [dict(r, size=int(r["size"]), run=int(r["run"]), objects=int(r["objects"]),
                         mean=float(r["mean"]), per_robot=float(r["per_robot"]))
                    for r in csv.DictReader(f)]
        write_table(rows, a.out, a.arenas.split(","), [int(x) for x in a.sizes.split(",")])
        svg(rows, os.path.join(a.out, "team_size.svg"))
        return
    with open(os.path.join(a.study, "config.toml"), "rb") as f:
        cfg = tomllib.load(f)
    runs = cfg["study"]["runs"]
    width = cfg["world"]["width"]
    lights = cfg["world"]["lights"]
    objects = cfg["posteval"]["objects"]
    os.makedirs(a.out, exist_ok=True)
    tmp = os.path.join(a.out, "trials")
    os.makedirs(tmp, exist_ok=True)
    rows = []
    for arena in a.arenas.split(","):
        for n in [int(x) for x in a.sizes.split(",")]:
            sets, objs = [], None
            if arena == "density":
                scale = n / 2
                w = width * scale
                sets = [f"world.width={w}",
                        "world.lights=[" + ",".join(f"[{x},{y * scale}]" for x, y in lights)
                        + "]"]
                objs = round(objects * scale)
            for i in range(1, runs + 1):
                for kind, team in [("generalist", f"G{i}x{n}"),
                                   ("in-order", f"D{i}x{n // 2}+C{i}x{n - n // 2}")]:
                    f = os.path.join(tmp, f"{arena}-{n}-{team}.csv")
                    mean = run_team(a.atta, a.study, team, f, a.threads, sets, objs)
                    rows.append({"arena": arena, "size": n, "kind": kind, "run": i,
                                 "team": team, "objects": objs or objects,
                                 "mean": mean, "per_robot": mean / n})
                    print(f"{arena} N={n} {team}: {mean}", file=sys.stderr)
    with open(os.path.join(a.out, "team_size.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    write_table(rows, a.out, a.arenas.split(","), [int(x) for x in a.sizes.split(",")])
    svg(rows, os.path.join(a.out, "team_size.svg"))


if __name__ == "__main__":
    main()
