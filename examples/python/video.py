"""Record an episode as an MP4 video (ForagingEnv's rgb_array frames piped to ffmpeg).

    python examples/python/video.py --out episode.mp4 [--genome FILE] [--behaviour generalist]
        [--seed 1] [--width 640] [--seconds 60]

The robot is driven by the genome's network (`atta.Network`; e.g. a best/gen-XXXX.genome
of a run, or the --out of cma_generalist.py); without --genome a random genome drives it.
Needs the `ffmpeg` program. The video plays at 10 frames/s, i.e. real time.
"""

import argparse
import os
import shutil
import subprocess

import numpy as np

import atta


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--genome", default=None)
    p.add_argument("--behaviour", default="generalist", choices=atta.BEHAVIOURS)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--seconds", type=float, default=60.0, help="at most this much of the episode")
    a = p.parse_args()
    if os.path.exists(a.out):
        p.error(f"--out {a.out} exists; choose another file (results are never overwritten)")
    if shutil.which("ffmpeg") is None:
        p.error("this example needs the ffmpeg program")

    genes = (atta.load_genome(a.genome) if a.genome
             else np.random.default_rng(a.seed).uniform(-1, 1, atta.genome_length()))
    net = atta.Network(genes)
    env = atta.ForagingEnv(a.behaviour, render_mode="rgb_array", render_width=a.width)
    obs, _ = env.reset(seed=a.seed)
    frames, total = [env.render()], 0.0
    for _ in range(min(env.max_steps, int(round(a.seconds * 10)))):
        obs, reward, _, truncated, _ = env.step(net(obs))
        total += reward
        frames.append(env.render())
        if truncated:
            break
    h, w, _ = frames[0].shape
    root, ext = os.path.splitext(a.out)
    tmp = f"{root}.tmp-{os.getpid()}{ext or '.mp4'}"
    cmd = ["ffmpeg", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
           "-s", f"{w}x{h}", "-r", "10", "-i", "-",
           "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2:color=white", "-pix_fmt", "yuv420p", tmp]
    subprocess.run(cmd, input=b"".join(f.tobytes() for f in frames), check=True)
    os.replace(tmp, a.out)
    print(f"wrote {a.out}: {len(frames)} frames ({w}x{h}), {a.behaviour} score {total:g}")


if __name__ == "__main__":
    main()
