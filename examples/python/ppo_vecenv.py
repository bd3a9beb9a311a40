"""A short PPO run (Stable-Baselines3) on atta.VecEnv. Optional: needs torch.

    pip install ./python stable-baselines3
    python examples/python/ppo_vecenv.py [--behaviour collector] [--envs 64]
        [--timesteps 300000] [--threads N] [--seed 0]

SB3 has its own vectorised-environment interface; `AttaVecEnv` below adapts atta.VecEnv to
it (the worlds are still stepped together in Rust). The collector setup (objects start in
the cache, 60 s episodes) gives a denser reward than the generalist's. The script prints
the mean return (= fitness, objects in the nest) of the random and of the trained policy
over the same 64 evaluation episodes. Not run in CI (torch is heavy).
"""

import argparse

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env.base_vec_env import VecEnv as SB3VecEnv

import atta


class AttaVecEnv(SB3VecEnv):
    """atta.VecEnv behind SB3's VecEnv API (same-step auto-reset, terminal_observation)."""

    def __init__(self, n, behaviour, threads=None, seed=0):
        self.venv = atta.VecEnv(n, behaviour, threads=threads)
        self._next_seed = seed
        self._actions = None
        super().__init__(n, self.venv.single_observation_space, self.venv.single_action_space)

    def reset(self):
        obs, _ = self.venv.reset(seed=self._next_seed)
        self._next_seed += self.num_envs
        return obs

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        infos = [{} for _ in range(self.num_envs)]
        if "final_obs" in info:
            for i in np.flatnonzero(info["_final_obs"]):
                infos[i]["terminal_observation"] = info["final_obs"][i]
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
        return obs, rew.astype(np.float32), term | trunc, infos

    def close(self):
        pass

    def get_attr(self, attr_name, indices=None):
        value = None if attr_name == "render_mode" else getattr(self.venv, attr_name)
        return [value] * len(self._get_indices(indices))

    def set_attr(self, attr_name, value, indices=None):
        raise AttributeError("atta.VecEnv worlds have no settable attributes")

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise AttributeError("atta.VecEnv worlds have no per-world methods")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._get_indices(indices))


def mean_return(policy, behaviour, episodes=64, seed=10_000):
    """Mean return of `policy(obs) -> actions` over `episodes` episodes run together."""
    venv = atta.VecEnv(episodes, behaviour)
    obs, _ = venv.reset(seed=seed)
    total = np.zeros(episodes)
    for _ in range(venv.max_steps):
        obs, rew, _, _, _ = venv.step(policy(obs))
        total += rew
    return total.mean()


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--behaviour", default="collector", choices=atta.BEHAVIOURS)
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--timesteps", type=int, default=300_000)
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()

    rng = np.random.default_rng(a.seed)
    before = mean_return(lambda o: rng.uniform(-1, 1, (len(o), 2)), a.behaviour)
    env = AttaVecEnv(a.envs, a.behaviour, a.threads, a.seed)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=2048, seed=a.seed, verbose=0)
    model.learn(total_timesteps=a.timesteps)
    after = mean_return(lambda o: model.predict(o, deterministic=True)[0], a.behaviour)
    print(f"PPO ({a.timesteps} steps, {a.behaviour}): mean return {after:.2f} objects "
          f"(random policy {before:.2f}) over 64 evaluation episodes")


if __name__ == "__main__":
    main()
