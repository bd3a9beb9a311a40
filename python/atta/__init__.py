"""atta: fast deterministic swarm-robotics foraging environments and evaluator.

A thin shell over atta's Rust crates (the simulator, the behaviours, the evaluator): the
world, start conditions, rewards and seeding are those of ``atta evaluate`` /
``atta reproduce``. See docs/python.md for the observation and action tables.

- :class:`ForagingEnv` — a ``gymnasium.Env`` of one behaviour's single-robot setup.
- :class:`TeamEnv` — a PettingZoo ``ParallelEnv`` of a post-evaluation team of any size.
- :class:`VecEnv` — ``n`` worlds stepped in Rust, NumPy in and out, auto-reset.
- :func:`evaluate`, :func:`evaluate_population` — atta's evaluator (as ``atta evaluate``).
- :func:`load_study` — a study folder as pandas DataFrames.
- :func:`load_trajectory` — the trajectory ``atta replay --out`` writes, as DataFrames.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from typing import Any, Optional, Sequence, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _atta

__all__ = [
    "ForagingEnv",
    "Network",
    "TeamEnv",
    "VecEnv",
    "evaluate",
    "evaluate_population",
    "evaluate_episode",
    "load_genome",
    "genome_length",
    "default_config",
    "load_study",
    "load_trajectory",
    "Trajectory",
    "Study",
    "OBSERVATION_NAMES",
    "GENERATION_COLUMNS",
    "ACTION_NAMES",
    "BEHAVIOURS",
]

__version__ = _atta.VERSION

#: Behaviour names (the evolved roles).
BEHAVIOURS = ("generalist", "dropper", "collector")

#: Names of the 21 inputs, in observation order (see docs/python.md for units).
OBSERVATION_NAMES = tuple(
    [f"ir_{k}" for k in range(1, 8)]
    + ["lidar_front", "lidar_front_left", "lidar_left", "lidar_back_left",
       "lidar_back", "lidar_back_right", "lidar_right", "lidar_front_right"]
    + ["ground_front_left", "ground_front_right", "ground_side_left", "ground_side_right"]
    + ["light_direction", "carrying"]
)

#: Columns of a run's history (``generations.csv``; fitness = objects).
GENERATION_COLUMNS = ("generation", "best", "mean", "median", "worst", "evaluations")

#: Names of the two action values.
ACTION_NAMES = ("y1_forward", "y2_turn")

PathLike = Union[str, "os.PathLike[str]"]


def _path(config: Optional[PathLike]) -> Optional[str]:
    return None if config is None else os.fspath(config)


def _random_master(rng: Optional[np.random.Generator] = None) -> int:
    rng = rng if rng is not None else np.random.default_rng()
    return int(rng.integers(0, 2**63, dtype=np.int64))


def _check_seed(seed: Any) -> int:
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed must be a non-negative int, got {seed!r}")
    if not 0 <= int(seed) < 2**64:
        raise ValueError(f"seed must be in [0, 2**64), got {seed}")
    return int(seed)


def _obs_space(shape) -> spaces.Box:
    return spaces.Box(0.0, 1.0, shape=shape, dtype=np.float32)


def _act_space(shape) -> spaces.Box:
    return spaces.Box(-1.0, 1.0, shape=shape, dtype=np.float32)


class _Seeding:
    """Episode seeds: ``reset(seed=s)`` starts episode 0 of master seed ``s``; each later
    ``reset()`` starts the next episode (1, 2, ...) of the same master seed; the first
    ``reset()`` without a seed draws a master seed at random."""

    def __init__(self) -> None:
        self.master: Optional[int] = None
        self.episode = 0

    def next(self, seed: Optional[int], rng: Optional[np.random.Generator]) -> tuple[int, int]:
        if seed is not None:
            self.master, self.episode = _check_seed(seed), 0
        elif self.master is None:
            self.master, self.episode = _random_master(rng), 0
        else:
            self.episode += 1
        return self.master, self.episode


class ForagingEnv(gym.Env):
    """One behaviour's single-robot setup as a Gymnasium environment.

    Observation: the robot's 21 sensor inputs (``Box(0, 1, (21,), float32)``, order in
    :data:`OBSERVATION_NAMES`). Action: ``(y1, y2)`` in ``Box(-1, 1, (2,), float32)``
    (forward speed fraction, negative = stop; turning rate fraction, positive = left).
    One step is one control step (0.1 s). Reward: change of the number of objects in the
    behaviour's fitness area, so an episode's return is the behaviour's fitness.
    Truncated after the behaviour's ``eval_time``; never terminated.

    ``config`` is a path to an atta TOML configuration (``atta config`` prints the
    defaults); ``render_mode="rgb_array"`` makes :meth:`render` return a top-down frame
    ``render_width`` pixels wide. ``dtype=np.float64`` gives the observations unrounded
    (as the simulator computes them and the evolved networks read them).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        behaviour: str = "generalist",
        config: Optional[PathLike] = None,
        render_mode: Optional[str] = None,
        render_width: int = 600,
        dtype=np.float32,
    ) -> None:
        self._dtype = np.dtype(dtype)
        if self._dtype not in (np.float32, np.float64):
            raise ValueError(f"dtype must be float32 or float64, got {self._dtype}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._env = _atta.Env(behaviour=behaviour, config=_path(config))
        self.behaviour = behaviour
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self.observation_space = spaces.Box(0.0, 1.0, shape=(_atta.N_INPUTS,), dtype=self._dtype)
        self.action_space = _act_space((2,))
        self._seeding = _Seeding()

    @property
    def max_steps(self) -> int:
        """Control steps of an episode (``eval_time`` / 0.1 s)."""
        return self._env.max_steps

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        master, episode = self._seeding.next(seed, self.np_random)
        obs = self._env.reset(master, episode)[0].astype(self._dtype)
        return obs, self._info()

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        obs, reward, truncated = self._env.step(a)
        return obs[0].astype(self._dtype), float(reward), False, bool(truncated), self._info()

    def _info(self) -> dict:
        return {"score": self._env.score, "episode_seed": self._env.seed}

    def render(self):
        if self.render_mode == "rgb_array":
            return self._env.render(self.render_width)
        return None

    @property
    def objects_per_area(self) -> tuple:
        """Objects in (nest, cache, slope, source) now."""
        return tuple(self._env.objects_per_area)

    @property
    def poses(self) -> np.ndarray:
        """Robot poses (x m, y m, theta rad), one row per robot."""
        return self._env.poses


try:  # PettingZoo is optional: TeamEnv keeps the same API without it.
    from pettingzoo import ParallelEnv as _ParallelBase
except ImportError:  # pragma: no cover - exercised only without pettingzoo
    _ParallelBase = object


def _native_team(team) -> dict:
    if isinstance(team, str):
        return {"team": team}
    return {"roles": [str(r) for r in team]}


class TeamEnv(_ParallelBase):
    """A post-evaluation team of any size as a PettingZoo ``ParallelEnv``.

    ``team`` is in atta's team notation: ``"G"`` (two generalists), ``"Gx4"`` (four),
    ``"D+C"`` (a dropper and a collector), ``"Dx3+Cx5"`` (three droppers, five
    collectors); post-evaluation names such as ``"G2x4"`` or ``"D1+C3"`` are accepted
    (run numbers do not matter: the controllers are yours). Or a list of role names, one
    per robot, e.g. ``["collector", "dropper"]``. Robots start as in post-evaluation:
    generalists alternately in the nest and the source, collectors in the nest, droppers
    in the source, with ``posteval.objects`` objects in the source; robots that start in
    the nest come first (episode ``k`` of seed ``s`` starts as post-evaluation trial
    ``k`` of a study with seed ``s``). A team that does not fit its start areas is
    refused with a ``ValueError`` naming the area.

    Agents are named ``"<role>_<robot>"`` (``"collector_0"``, ``"dropper_1"``). Each gets
    its own 21 inputs and action ``(y1, y2)``; all share the team reward: objects gained
    in the nest per step. Truncated after ``posteval.time``.
    """

    metadata = {"name": "atta_team_v0", "render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        team: Union[str, Sequence[str]] = "D+C",
        config: Optional[PathLike] = None,
        render_mode: Optional[str] = None,
        render_width: int = 600,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._env = _atta.Env(config=_path(config), **_native_team(team))
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self.possible_agents = [f"{r}_{i}" for i, r in enumerate(self._env.roles)]
        self.agents: list[str] = []
        self._obs_space = _obs_space((_atta.N_INPUTS,))
        self._act_space = _act_space((2,))
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = {a: self._act_space for a in self.possible_agents}
        self._seeding = _Seeding()

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    @property
    def max_steps(self) -> int:
        """Control steps of an episode (``posteval.time`` / 0.1 s)."""
        return self._env.max_steps

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        master, episode = self._seeding.next(seed, None)
        obs = self._env.reset(master, episode).astype(np.float32)
        self.agents = list(self.possible_agents)
        return (
            {a: obs[i] for i, a in enumerate(self.agents)},
            {a: {"episode_seed": (master, episode)} for a in self.agents},
        )

    def step(self, actions: dict):
        a = np.zeros((len(self.possible_agents), 2))
        for i, name in enumerate(self.possible_agents):
            if name in actions and actions[name] is not None:
                a[i] = np.asarray(actions[name], dtype=np.float64).reshape(2)
        obs, reward, truncated = self._env.step(a.reshape(-1))
        obs = obs.astype(np.float32)
        agents = self.agents
        observations = {n: obs[self.possible_agents.index(n)] for n in agents}
        rewards = {n: float(reward) for n in agents}
        terminations = {n: False for n in agents}
        truncations = {n: bool(truncated) for n in agents}
        infos = {n: {"score": self._env.score} for n in agents}
        if truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def render(self):
        if self.render_mode == "rgb_array":
            return self._env.render(self.render_width)
        return None

    def close(self) -> None:
        pass


class VecEnv(gym.vector.VectorEnv):
    """``n`` worlds stepped together in Rust (GIL released, ``threads`` threads).

    ``behaviour`` as in :class:`ForagingEnv`, or ``team`` as in :class:`TeamEnv` (then
    observations are ``(n, 2, 21)`` and actions ``(n, 2, 2)``). ``reset(seed=s)`` starts
    world ``i`` as ``ForagingEnv.reset(seed=s + i)`` would; ``step(actions)`` returns
    NumPy arrays ``(observations (n, 21) float32, rewards (n,) float64, terminated (n,)
    bool, truncated (n,) bool, infos)``. A world whose episode ends starts its next
    episode in the same step (its row of observations is the new episode's first); its
    last observation is in ``infos["final_obs"]`` (rows where ``infos["_final_obs"]``).
    """

    def __init__(
        self,
        n: int,
        behaviour: Optional[str] = "generalist",
        team: Union[None, str, Sequence[str]] = None,
        config: Optional[PathLike] = None,
        threads: Optional[int] = None,
    ) -> None:
        kw: dict = {"config": _path(config), "threads": threads}
        if team is not None:
            kw.update(_native_team(team))
        else:
            kw["behaviour"] = behaviour
        self._batch = _atta.Batch(int(n), **kw)
        self.num_envs = int(n)
        self._robots = len(self._batch.roles)
        self._team = team is not None
        if self._team:
            self.single_observation_space = _obs_space((self._robots, _atta.N_INPUTS))
            self.single_action_space = _act_space((self._robots, 2))
        else:
            self.single_observation_space = _obs_space((_atta.N_INPUTS,))
            self.single_action_space = _act_space((2,))
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        try:
            self.metadata = {"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}
        except AttributeError:  # gymnasium < 1.1
            self.metadata = {"autoreset_mode": "same-step"}
        self.render_mode = None
        self.closed = False

    @property
    def threads(self) -> int:
        """Threads stepping the worlds."""
        return self._batch.threads

    @property
    def roles(self) -> tuple:
        """Role names of a world's robots."""
        return tuple(self._batch.roles)

    @property
    def max_steps(self) -> int:
        """Control steps of an episode."""
        return self._batch.max_steps

    def _shape(self, obs: np.ndarray) -> np.ndarray:
        return obs.reshape(self.num_envs, self._robots, _atta.N_INPUTS) if self._team else obs

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        master = _random_master() if seed is None else _check_seed(seed)
        return self._shape(self._batch.reset(master)), {}

    def step(self, actions):
        a = np.ascontiguousarray(actions, dtype=np.float64)
        if a.shape != self.action_space.shape and a.size != np.prod(self.action_space.shape):
            raise ValueError(f"expected actions of shape {self.action_space.shape}, got {a.shape}")
        a = a.reshape(self.num_envs, -1)
        obs, rewards, truncated, final = self._batch.step(a)
        infos: dict = {}
        if final is not None:
            infos["final_obs"] = self._shape(final)
            infos["_final_obs"] = truncated.copy()
        terminated = np.zeros(self.num_envs, dtype=bool)
        return self._shape(obs), rewards, terminated, truncated, infos

    def close_extras(self, **kwargs) -> None:
        pass


gym.register(id="atta/Foraging-v0", entry_point="atta:ForagingEnv")


class Network:
    """A genome's controller: the evolved robots' network (21-8-2 tanh by default, gene
    order in docs/formats.md) as a policy. ``net(obs)`` maps observations of shape
    ``(..., 21)`` to actions ``(..., 2)``, so it drives :class:`ForagingEnv`,
    :class:`TeamEnv` (per agent) and :class:`VecEnv` alike. With a recurrent
    ``controller.kind`` (``elman``, ``ctrnn``) each observation row (robot) keeps its own
    state from call to call, from zero; :meth:`reset` starts them over (call it when an
    episode ends)."""

    def __init__(self, genes, config: Optional[PathLike] = None) -> None:
        g = np.ascontiguousarray(genes, dtype=np.float64)
        if g.ndim != 1:
            raise ValueError(f"genes must be a 1-D array, got shape {g.shape}")
        self._net = _atta.Controller(g, _path(config))

    def __call__(self, obs) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float64)
        out = self._net.forward(np.ascontiguousarray(x.reshape(-1, x.shape[-1])))
        return out.reshape(x.shape[:-1] + (2,))

    def reset(self) -> None:
        """Sets every row's recurrent state back to zero (nothing to do for ``ffnn``)."""
        self._net.reset()


def genome_length(config: Optional[PathLike] = None) -> int:
    """Genes of the configured controller (194 for the default 21-8-2 network)."""
    return _atta.genome_length(_path(config))


def default_config() -> str:
    """The default configuration as commented TOML (as ``atta config`` prints it)."""
    return _atta.default_config()


def load_genome(path: PathLike, config: Optional[PathLike] = None) -> np.ndarray:
    """Reads a genome file (one gene per line, ``#`` comments) as ``atta evaluate`` does."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    return np.asarray(_atta.parse_genome(text, os.fspath(path), _path(config)))


def evaluate_episode(
    genes, behaviour: str = "generalist", seed: int = 0, episode: int = 0,
    config: Optional[PathLike] = None,
) -> float:
    """Fitness of the genome's network in episode ``episode`` of seed ``seed`` of
    :class:`ForagingEnv`: the return of that episode driven by ``Network(genes)`` on
    ``dtype=np.float64`` observations (``reset(seed=seed)`` is episode 0, each further
    ``reset()`` the next)."""
    g = np.ascontiguousarray(genes, dtype=np.float64)
    if g.ndim != 1:
        raise ValueError(f"genes must be a 1-D array, got shape {g.shape}")
    return _atta.evaluate_episode(g, behaviour, _check_seed(seed), int(episode), _path(config))


def evaluate_population(
    genomes,
    behaviour: str = "generalist",
    trials: Optional[int] = None,
    seed: Optional[int] = None,
    config: Optional[PathLike] = None,
    threads: Optional[int] = None,
) -> np.ndarray:
    """Fitness of every genome (rows of ``genomes``) in ``trials`` fresh trials of the
    behaviour's setup, on ``threads`` threads: an array (genomes, trials).

    Seeded exactly as ``atta evaluate`` (default ``trials`` = ``posteval.selection_trials``,
    default ``seed`` = ``study.seed`` of the configuration): start conditions depend on the
    trial, noise on the genome and the trial, so a genome's scores do not depend on the
    population it is evaluated in.
    """
    g = np.ascontiguousarray(genomes, dtype=np.float64)
    if g.ndim != 2:
        raise ValueError(f"genomes must be a 2-D array (genomes, genes), got shape {g.shape}")
    return _atta.evaluate_batch(
        g, behaviour, trials=trials, seed=None if seed is None else _check_seed(seed),
        config=_path(config), threads=threads,
    )


def evaluate(
    genes,
    behaviour: str = "generalist",
    trials: Optional[int] = None,
    seed: Optional[int] = None,
    config: Optional[PathLike] = None,
    threads: Optional[int] = None,
) -> np.ndarray:
    """Fitness of one genome in each trial (array of ``trials``), as ``atta evaluate``
    prints them (same seeds, bit for bit)."""
    g = np.asarray(genes, dtype=np.float64)
    if g.ndim != 1:
        raise ValueError(f"genes must be a 1-D array, got shape {g.shape}")
    return evaluate_population(g[None, :], behaviour, trials, seed, config, threads)[0]


@dataclasses.dataclass
class Study:
    """A study folder's tables (pandas DataFrames; ``None`` when the file is missing)."""

    #: ``behaviour, run, generation, best, mean, median, worst, evaluations``, all runs
    #: (``behaviour`` ``coevolved-dropper``/``coevolved-collector`` for coevolution runs).
    generations: Any
    #: ``posteval/scores.csv``: one row per (team, trial).
    scores: Any
    #: ``posteval/selection.csv``: single-robot selection means of droppers and collectors.
    selection: Any
    #: The study's master seed.
    seed: int


def load_study(path: PathLike) -> Study:
    """Reads a study folder written by ``atta reproduce`` into pandas DataFrames.

    Each run's history is read and checked by atta's own code, as a resume checks it: the
    run's manifest and configuration, and the seals its checkpoint keeps of
    ``generations.csv`` and ``history.bin``. Only committed generations are returned. If
    ``generations.csv`` was changed after atta wrote it, the data comes from the sealed
    copy ``history.bin`` and a :class:`UserWarning` names the changed file; if neither
    copy is intact (or the folder is not this study's), a :class:`ValueError` names the
    file.
    """
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("atta.load_study needs pandas: pip install pandas") from e
    files = _atta.study_files(os.fspath(path))
    frames = []
    for behaviour, run, rows, notes in files["runs"]:
        for note in notes:
            warnings.warn(note, UserWarning, stacklevel=2)
        df = pd.DataFrame(rows, columns=list(GENERATION_COLUMNS))
        df = df.astype({"generation": "int64", "evaluations": "int64"})
        df.insert(0, "run", run)
        df.insert(0, "behaviour", behaviour)
        frames.append(df)
    generations = pd.concat(frames, ignore_index=True) if frames else None

    def table(p):
        return pd.read_csv(p) if os.path.exists(p) else None

    return Study(generations, table(files["scores"]), table(files["selection"]), files["seed"])


@dataclasses.dataclass
class Trajectory:
    """The trajectory of a replay (pandas DataFrames; columns in docs/formats.md)."""

    #: ``PAGE.csv``: one row per (time, robot): pose, speeds, held object, the 21 inputs
    #: (``OBSERVATION_NAMES``) and the motor outputs ``y1``, ``y2`` (empty at the last time).
    robots: Any
    #: ``PAGE.objects.csv``: every object at time 0, then a row when an object changes.
    objects: Any

    def objects_at_every_time(self):
        """One row per (time, object) at every time of :attr:`robots`, each object's last
        row carried forward (for many objects and long trials this table is large)."""
        import pandas as pd

        times = np.sort(self.robots["time_s"].unique())
        ids = np.sort(self.objects["object"].unique())
        index = pd.MultiIndex.from_product([times, ids], names=["time_s", "object"])
        rows = self.objects.set_index(["time_s", "object"]).reindex(index)
        return rows.groupby(level="object").ffill().reset_index().astype(
            {"held_by": "int64"}
        )


def load_trajectory(page: PathLike) -> Trajectory:
    """Reads the trajectory ``atta replay --out PAGE.html`` writes next to the page
    (``PAGE.csv`` and ``PAGE.objects.csv``); ``page`` is the page's path."""
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("atta.load_trajectory needs pandas: pip install pandas") from e
    base, _ = os.path.splitext(os.fspath(page))
    return Trajectory(pd.read_csv(base + ".csv"), pd.read_csv(base + ".objects.csv"))
