"""The environments: API checkers, seeding, VecEnv against single environments, frames."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import atta


def actions(k: int, shape) -> np.ndarray:
    """A fixed, varied action sequence (forward-biased so the robots move)."""
    rng = np.random.default_rng(1000 + k)
    a = rng.uniform(-1, 1, shape)
    a[..., 0] = np.abs(a[..., 0])
    return a


@pytest.mark.parametrize("behaviour", atta.BEHAVIOURS)
def test_gymnasium_check_env_passes(behaviour):
    env = gymnasium.make("atta/Foraging-v0", behaviour=behaviour, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)
    env = env.unwrapped
    assert env.observation_space.shape == (21,)
    assert env.max_steps == {"generalist": 2400, "dropper": 600, "collector": 600}[behaviour]


@pytest.mark.parametrize("team", ["D+C", "G", ["generalist", "dropper"], "D2+C1"])
def test_pettingzoo_parallel_api_test_passes(team, short_config):
    env = atta.TeamEnv(team, config=short_config)
    parallel_api_test(env, num_cycles=100)
    assert len(env.possible_agents) == 2


@pytest.mark.parametrize(
    "team, agents",
    [
        ("Gx4", ["generalist_0", "generalist_1", "generalist_2", "generalist_3"]),
        ("Dx3+Cx5", [f"collector_{i}" for i in range(5)] + [f"dropper_{i}" for i in range(5, 8)]),
        (["dropper", "collector", "collector"], ["collector_0", "collector_1", "dropper_2"]),
    ],
)
def test_teams_of_any_size_take_the_team_notation(team, agents, short_config):
    env = atta.TeamEnv(team, config=short_config)
    assert env.possible_agents == agents
    obs, _ = env.reset(seed=4)
    # Nest robots first: collectors (and every other generalist) start in the nest.
    poses = env._env.poses
    nest = [a for a in agents if a.startswith("collector")] or agents[: (len(agents) + 1) // 2]
    assert all(poses[agents.index(a)][0] < 1.5 for a in nest)
    parallel_api_test(env, num_cycles=30)
    vec = atta.VecEnv(2, team=team, config=short_config, threads=1)
    o, _ = vec.reset(seed=4)
    assert o.shape == (2, len(agents), 21)
    np.testing.assert_array_equal(o[0], np.stack([obs[a] for a in agents]))


def test_team_agents_are_named_by_role_and_share_the_reward(short_config):
    env = atta.TeamEnv("D+C", config=short_config)
    assert env.possible_agents == ["collector_0", "dropper_1"]
    obs, infos = env.reset(seed=3)
    assert set(obs) == set(env.possible_agents) and obs["dropper_1"].shape == (21,)
    steps = 0
    while env.agents:
        obs, rew, term, trunc, info = env.step({a: actions(steps, 2) for a in env.agents})
        assert len(set(rew.values())) == 1
        steps += 1
    assert steps == env.max_steps == 25
    assert all(trunc.values()) and not any(term.values())


def rollout(env, seed, steps, episodes=1):
    """Observations and rewards of `episodes` episodes with the fixed action sequence."""
    trace = []
    for e in range(episodes):
        obs, info = env.reset(seed=seed) if e == 0 else env.reset()
        trace.append(obs)
        for k in range(steps):
            obs, r, term, trunc, info = env.step(actions(k, 2))
            trace.append(obs)
            trace.append(np.array([r, term, trunc]))
    return np.concatenate([np.ravel(t) for t in trace])


def test_seeding_is_deterministic():
    a = rollout(atta.ForagingEnv("dropper"), seed=5, steps=200, episodes=2)
    b = rollout(atta.ForagingEnv("dropper"), seed=5, steps=200, episodes=2)
    c = rollout(atta.ForagingEnv("dropper"), seed=6, steps=200, episodes=2)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    # reset() without a seed goes on to the next episode of the same master seed.
    env = atta.ForagingEnv("dropper")
    env.reset(seed=5)
    _, info = env.reset()
    assert info["episode_seed"] == (5, 1)
    first, _ = env.reset(seed=5)
    again, _ = atta.ForagingEnv("dropper").reset(seed=5)
    assert np.array_equal(first, again)


def test_return_is_the_score_and_the_episode_is_truncated_at_eval_time(short_config):
    env = atta.ForagingEnv("dropper", config=short_config)
    total, steps = 0.0, 0
    _, info = env.reset(seed=2)
    start = info["score"]
    while True:
        _, r, term, trunc, info = env.step(actions(steps, 2))
        total += r
        steps += 1
        assert not term
        if trunc:
            break
    assert steps == 30
    assert start + total == info["score"] == env.objects_per_area[1]


@pytest.mark.parametrize("threads", [1, 2])
def test_vecenv_equals_n_single_environments_step_for_step(short_config, threads):
    n, steps = 40, 70  # 2 s episodes (20 steps): three auto-resets
    vec = atta.VecEnv(n, "generalist", config=short_config, threads=threads)
    singles = [atta.ForagingEnv("generalist", config=short_config) for _ in range(n)]
    obs, _ = vec.reset(seed=100)
    assert obs.shape == (n, 21) and obs.dtype == np.float32
    for i, e in enumerate(singles):
        o, _ = e.reset(seed=100 + i)
        assert np.array_equal(o, obs[i])
    ends = 0
    for k in range(steps):
        a = actions(k, (n, 2))
        obs, rew, term, trunc, info = vec.step(a)
        assert rew.shape == (n,) and not term.any()
        for i, e in enumerate(singles):
            o, r, _, t, _ = e.step(a[i])
            assert (r, t) == (rew[i], trunc[i])
            if t:
                ends += 1
                assert info["_final_obs"][i]
                assert np.array_equal(o, info["final_obs"][i])
                o, _ = e.reset()
            assert np.array_equal(o, obs[i]), (k, i)
    assert ends == 3 * n


def test_team_vecenv_equals_team_environments(short_config):
    n = 3
    vec = atta.VecEnv(n, team="D+C", config=short_config, threads=2)
    envs = [atta.TeamEnv("D+C", config=short_config) for _ in range(n)]
    obs, _ = vec.reset(seed=9)
    assert obs.shape == (n, 2, 21)
    for i, e in enumerate(envs):
        o, _ = e.reset(seed=9 + i)
        assert np.array_equal(np.stack([o["collector_0"], o["dropper_1"]]), obs[i])
    for k in range(24):
        a = actions(k, (n, 2, 2))
        obs, rew, _, trunc, _ = vec.step(a)
        for i, e in enumerate(envs):
            o, r, _, t, _ = e.step({"collector_0": a[i, 0], "dropper_1": a[i, 1]})
            assert np.array_equal(np.stack([o["collector_0"], o["dropper_1"]]), obs[i])
            assert r["collector_0"] == rew[i] and t["dropper_1"] == trunc[i]


def test_vecenv_does_not_depend_on_the_thread_count():
    def run(threads):
        vec = atta.VecEnv(300, "collector", threads=threads)
        out = [vec.reset(seed=1)[0]]
        for k in range(50):
            o, r, _, _, _ = vec.step(actions(k, (300, 2)))
            out += [o, r]
        return np.concatenate([np.ravel(x) for x in out])

    assert np.array_equal(run(1), run(2))


def test_rgb_frames_show_the_world_moving():
    env = atta.ForagingEnv("generalist", render_mode="rgb_array", render_width=300)
    env.reset(seed=1)
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[1:] == (300, 3)
    for k in range(30):
        env.step([1.0, 0.3])
    assert not np.array_equal(first, env.render())
    assert atta.ForagingEnv("generalist").render() is None


def test_bad_input_is_refused_with_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="unknown behaviour \"forager\""):
        atta.ForagingEnv("forager")
    with pytest.raises(ValueError, match="unknown team.*unknown role `X`"):
        atta.TeamEnv("X+Y")
    with pytest.raises(ValueError, match="zero robots"):
        atta.TeamEnv("Dx0+C")
    with pytest.raises(ValueError, match="at least one role"):
        atta.TeamEnv([])
    with pytest.raises(ValueError, match="unknown behaviour \"forager\""):
        atta.TeamEnv(["dropper", "forager"])
    with pytest.raises(ValueError, match=r"cannot start in the nest \(x 0–1.5 m"):
        atta.TeamEnv("Gx200")
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\nradiuss = 0.2\n")
    with pytest.raises(ValueError, match=r"bad\.toml.*radiuss"):
        atta.ForagingEnv(config=bad)
    with pytest.raises(RuntimeError, match="reset"):
        atta.ForagingEnv().step([1.0, 0.0])
    vec = atta.VecEnv(4)
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros((4, 2)))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(4, 2\)"):
        vec.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="threads"):
        atta.VecEnv(4, threads=0)


def test_network_follows_the_documented_gene_order_and_drives_the_envs():
    rng = np.random.default_rng(4)
    g = rng.uniform(-1, 1, atta.genome_length())
    net = atta.Network(g)
    # docs/formats.md: hidden weights (hidden-major), hidden biases, output weights, biases.
    w1, b1 = g[:168].reshape(8, 21), g[168:176]
    w2, b2 = g[176:192].reshape(2, 8), g[192:194]
    x = rng.uniform(0, 1, (5, 21))
    expected = np.tanh(np.tanh(x @ w1.T + b1) @ w2.T + b2)
    assert np.allclose(net(x), expected, rtol=0, atol=1e-12)
    assert net(x[0]).shape == (2,) and net(x.reshape(5, 1, 21)).shape == (5, 1, 2)
    vec = atta.VecEnv(3, team="G")
    obs, _ = vec.reset(seed=1)
    obs, *_ = vec.step(net(obs))
    assert obs.shape == (3, 2, 21)
    with pytest.raises(ValueError, match="needs 194"):
        atta.Network(g[:10])


@pytest.mark.parametrize("behaviour", atta.BEHAVIOURS)
def test_an_episode_driven_by_a_network_returns_its_evaluation_fitness(behaviour):
    rng = np.random.default_rng(11)
    for k in range(40):  # a few genomes that score something in episode 0 or 1
        g = rng.uniform(-1, 1, atta.genome_length())
        if atta.evaluate_episode(g, behaviour, seed=8) + atta.evaluate_episode(g, behaviour, 8, 1) > 0:
            break
    else:
        pytest.fail(f"no scoring {behaviour} genome among 40")
    net, env = atta.Network(g), atta.ForagingEnv(behaviour, dtype=np.float64)
    for episode in range(2):
        obs, info = env.reset(seed=8) if episode == 0 else env.reset()
        total, truncated = float(info["score"]), False
        while not truncated:
            obs, r, _, truncated, _ = env.step(net(obs))
            total += r
        assert total == atta.evaluate_episode(g, behaviour, seed=8, episode=episode)


def test_recurrent_networks_keep_one_state_per_row_and_drive_episodes(tmp_path):
    cfg = tmp_path / "elman.toml"
    cfg.write_text('[controller]\nkind = "elman"\n\n[collector]\neval_time = 20.0\n')
    assert atta.genome_length(cfg) == 258
    rng = np.random.default_rng(5)
    g = rng.uniform(-1, 1, 258)
    # docs/formats.md: hidden weights, recurrent weights (row h into unit h), biases, output.
    w1, r = g[:168].reshape(8, 21), g[168:232].reshape(8, 8)
    b1, w2, b2 = g[232:240], g[240:256].reshape(2, 8), g[256:258]
    x = rng.uniform(0, 1, (3, 2, 21))  # 3 steps of 2 robots
    h = np.zeros((2, 8))
    expected = []
    for t in range(3):
        h = np.tanh(x[t] @ w1.T + h @ r.T + b1)
        expected.append(np.tanh(h @ w2.T + b2))
    net = atta.Network(g, cfg)
    got = [net(x[t]) for t in range(3)]
    assert np.allclose(got, expected, rtol=0, atol=1e-12)
    net.reset()
    assert np.allclose(net(x[0]), expected[0], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="elman network"):
        atta.Network(g[:194], cfg)
    # A recurrent network drives an episode to its evaluation fitness.
    env = atta.ForagingEnv("collector", config=cfg, dtype=np.float64)
    net = atta.Network(g, cfg)
    obs, info = env.reset(seed=3)
    total, truncated = float(info["score"]), False
    while not truncated:
        obs, rew, _, truncated, _ = env.step(net(obs))
        total += rew
    assert total == atta.evaluate_episode(g, "collector", seed=3, config=cfg)
