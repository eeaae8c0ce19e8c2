"""roel.VectorBipedalWalker: N walkers in one call, autoreset as Gymnasium's vector environments."""
import numpy as np
import pytest

import roel


def actions(steps, n, seed=0):
    return np.random.default_rng(seed).uniform(-1, 1, (steps, n, 4)).astype(np.float32)


def test_batched_arrays_have_gymnasiums_shapes_and_dtypes():
    vec = roel.VectorBipedalWalker(3)
    obs, info = vec.reset(seed=0)
    assert obs.shape == (3, 24) and obs.dtype == np.float32 and info == {}
    obs, rewards, terminated, truncated, infos = vec.step(np.zeros((3, 4), np.float32))
    assert obs.shape == (3, 24) and rewards.shape == (3,) and rewards.dtype == np.float64
    assert terminated.dtype == np.bool_ and truncated.dtype == np.bool_ and infos == {}
    assert vec.observation_space.shape == (3, 24) and vec.single_action_space.shape == (4,)


def test_walker_i_is_the_single_walker_with_seed_plus_i():
    n, seed = 3, 5
    vec = roel.VectorBipedalWalker(n, encoding="normal", seed=seed)
    singles = [roel.BipedalWalker(encoding="normal", seed=seed + i) for i in range(n)]
    obs, _ = vec.reset(seed=11)
    np.testing.assert_array_equal(obs, np.stack([w.reset(seed=11 + i)[0] for i, w in enumerate(singles)]))
    for a in actions(30, n):
        obs, rewards, terminated, truncated, _ = vec.step(a)
        results = [w.step(a[i]) for i, w in enumerate(singles)]
        np.testing.assert_array_equal(obs, np.stack([r[0] for r in results]))
        np.testing.assert_array_equal(rewards, np.array([r[1] for r in results]))


def test_next_step_autoreset_resets_on_the_step_after_the_end():
    vec = roel.VectorBipedalWalker(2, encoding="flat", episode_steps=3)
    single = roel.BipedalWalker(encoding="flat", seed=0, episode_steps=3)
    vec.reset(seed=0)
    single.reset(seed=0)
    for t in range(3):
        obs, rewards, terminated, truncated, _ = vec.step(np.zeros((2, 4)))
    assert truncated.all() and not terminated.any()
    obs, rewards, terminated, truncated, _ = vec.step(np.ones((2, 4)))  # the action is ignored
    assert (rewards == 0).all() and not terminated.any() and not truncated.any()
    np.testing.assert_array_equal(obs[0], single.reset()[0])  # the reset stream goes on
    assert vec.metadata["autoreset_mode"] == "next_step"


def test_same_step_autoreset_returns_the_new_episode_and_the_final_observation():
    vec = roel.VectorBipedalWalker(2, encoding="flat", episode_steps=3, autoreset_mode="same_step")
    single = roel.BipedalWalker(encoding="flat", seed=0, episode_steps=3)
    vec.reset(seed=0)
    single.reset(seed=0)
    for t in range(2):
        _, _, _, _, infos = vec.step(np.zeros((2, 4)))
        single.step(np.zeros(4))
        assert infos == {}
    obs, rewards, terminated, truncated, infos = vec.step(np.zeros((2, 4)))
    last = single.step(np.zeros(4))
    assert truncated.all()
    assert infos["_final_obs"].all()
    np.testing.assert_array_equal(infos["final_obs"][0], last[0])
    np.testing.assert_array_equal(obs[0], single.reset()[0])


def test_threads_do_not_change_the_results():
    runs = []
    for threads in (1, 2):
        vec = roel.VectorBipedalWalker(4, encoding="normal", seed=2, threads=threads)
        out = [vec.reset(seed=1)[0]]
        out += [vec.step(a)[0] for a in actions(40, 4)]
        runs.append(np.array(out))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_wrong_shapes_and_settings_raise_roel_error():
    vec = roel.VectorBipedalWalker(2)
    with pytest.raises(roel.Error, match="call reset"):
        vec.step(np.zeros((2, 4)))
    vec.reset()
    with pytest.raises(roel.Error, match=r"shape \(2, 4\)"):
        vec.step(np.zeros((3, 4)))
    with pytest.raises(roel.Error, match="autoreset_mode"):
        roel.VectorBipedalWalker(2, autoreset_mode="sometimes")
    with pytest.raises(roel.Error, match="num_envs"):
        roel.VectorBipedalWalker(0)


def test_render_draws_one_walker():
    vec = roel.VectorBipedalWalker(2, render_size=(120, 80))
    vec.reset(seed=0)
    assert vec.render(1).shape == (80, 120, 3)
