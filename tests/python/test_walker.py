"""roel.BipedalWalker keeps Gymnasium's conventions for BipedalWalker-v3."""
import json
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import roel

# gymnasium/envs/box2d/bipedal_walker.py: the bounds Gymnasium declares.
GYM_HIGH = np.array([math.pi, 5, 5, 5, math.pi, 5, math.pi, 5, 5, math.pi, 5, math.pi, 5, 5] + [1] * 10, dtype=np.float32)
GYM_LOW = np.array([-math.pi, -5, -5, -5, -math.pi, -5, -math.pi, -5, -0.0, -math.pi, -5, -math.pi, -5, -0.0] + [-1] * 10,
                   dtype=np.float32)


def test_spaces_are_gymnasiums_bipedal_walker_v3_bounds():
    env = roel.BipedalWalker()
    assert env.observation_space.shape == (24,) and env.observation_space.dtype == np.float32
    np.testing.assert_array_equal(env.observation_space.low, GYM_LOW)
    np.testing.assert_array_equal(env.observation_space.high, GYM_HIGH)
    assert env.action_space.shape == (4,) and env.action_space.dtype == np.float32
    np.testing.assert_array_equal(env.action_space.low, -np.ones(4, np.float32))
    np.testing.assert_array_equal(env.action_space.high, np.ones(4, np.float32))


def test_reset_returns_a_float32_observation_and_an_info_dict():
    env = roel.BipedalWalker()
    obs, info = env.reset(seed=0)
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32 and obs.shape == (24,)
    assert info == {}
    assert env.observation_space.contains(obs)


def test_step_returns_observation_reward_terminated_truncated_info():
    env = roel.BipedalWalker()
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(np.zeros(4, np.float32))
    assert obs.dtype == np.float32 and obs.shape == (24,)
    assert isinstance(reward, float) and isinstance(terminated, bool) and isinstance(truncated, bool)
    assert info == {}


def test_reset_with_a_seed_replays_the_episode_and_without_continues_the_stream():
    env = roel.BipedalWalker(encoding="normal", seed=4)
    actions = np.random.default_rng(0).uniform(-1, 1, (50, 4)).astype(np.float32)

    def episode(seed=None):
        first, _ = env.reset(seed=seed)
        return [first] + [env.step(a)[0] for a in actions]

    a, b = episode(seed=7), episode(seed=7)
    np.testing.assert_array_equal(np.array(a), np.array(b))
    c = episode()  # the stream goes on: another initial push
    assert not np.array_equal(a[0], c[0])
    other = roel.BipedalWalker(encoding="normal", seed=4)
    other.reset(seed=7)
    np.testing.assert_array_equal(np.array([other.step(x)[0] for x in actions]), np.array(a[1:]))


def test_the_time_limit_is_truncation_not_termination():
    env = roel.BipedalWalker(encoding="flat", episode_steps=5)
    env.reset(seed=0)
    flags = [env.step(np.zeros(4))[2:4] for _ in range(5)]
    assert flags[:4] == [(False, False)] * 4
    assert flags[4] == (False, True)


def test_a_fall_terminates_with_reward_minus_100():
    env = roel.BipedalWalker(encoding="flat")
    env.reset(seed=0)
    # Hips forward, knees straight: the walker falls on its hull within a couple of seconds.
    for _ in range(400):
        obs, reward, terminated, truncated, _ = env.step(np.array([1, 1, 1, 1], np.float32))
        if terminated:
            break
    assert terminated and reward == -100.0


def test_bad_actions_raise_roel_error_with_the_key():
    env = roel.BipedalWalker()
    with pytest.raises(roel.Error, match="call reset"):
        env.step(np.zeros(4))
    env.reset(seed=0)
    with pytest.raises(roel.Error, match="key 'action'.*expected 4 numbers"):
        env.step(np.zeros(3))
    with pytest.raises(roel.Error, match=r"action\[2\]"):
        env.step(np.array([0, 0, np.nan, 0]))
    assert issubclass(roel.Error, ValueError)


def test_reset_refuses_options_it_does_not_have():
    with pytest.raises(roel.Error, match="options"):
        roel.BipedalWalker().reset(options={"terrain": 1})


def test_render_returns_an_rgb_array_of_the_scene():
    env = roel.BipedalWalker(render_size=(300, 200))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (200, 300, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10  # sky, ground, walker, lidar


def test_encodings_by_name_dict_json_or_object_and_bad_ones_refused():
    assert roel.BipedalWalker("hardcore").encoding == roel.Encoding.hardcore()
    assert roel.BipedalWalker({"ground_roughness": 1.5}).encoding.to_dict()["ground_roughness"] == 1.5
    assert roel.BipedalWalker(json.dumps({"ground_roughness": 2})).encoding.name.startswith("r2")
    assert roel.BipedalWalker(roel.Encoding.out_of_sample()).encoding == roel.Encoding("out_of_sample")
    with pytest.raises(roel.Error, match="ground_roughness"):
        roel.BipedalWalker({"ground_roughness": 50})
    with pytest.raises(roel.Error, match="expected flat, normal, hardcore"):
        roel.BipedalWalker("mountains")


def test_with_gymnasium_installed_the_walker_is_a_gymnasium_env_with_real_spaces(tmp_path):
    # Gymnasium is not a Debian package; a stand-in with its names checks roel's other branch.
    stub = tmp_path / "gymnasium"
    (stub / "vector").mkdir(parents=True)
    (stub / "__init__.py").write_text(textwrap.dedent("""
        from . import spaces, vector
        class Env:
            def reset(self, *, seed=None, options=None):
                self.reset_seed = seed
    """))
    (stub / "spaces.py").write_text(textwrap.dedent("""
        import numpy as np
        class Box:
            def __init__(self, low, high, shape=None, dtype=np.float32):
                self.low, self.high, self.dtype = np.asarray(low, dtype), np.asarray(high, dtype), np.dtype(dtype)
                self.shape = self.low.shape
    """))
    (stub / "vector" / "__init__.py").write_text(textwrap.dedent("""
        import enum
        from . import utils
        class VectorEnv: pass
        class AutoresetMode(enum.Enum):
            NEXT_STEP = "NextStep"
            SAME_STEP = "SameStep"
    """))
    (stub / "vector" / "utils.py").write_text(textwrap.dedent("""
        import numpy as np
        from ..spaces import Box
        def batch_space(space, n):
            return Box(np.stack([space.low] * n), np.stack([space.high] * n))
    """))
    program = textwrap.dedent("""
        import gymnasium, roel
        env = roel.BipedalWalker()
        assert isinstance(env, gymnasium.Env) and isinstance(env.observation_space, gymnasium.spaces.Box)
        env.reset(seed=3)
        assert env.reset_seed == 3
        vec = roel.VectorBipedalWalker(2)
        assert isinstance(vec, gymnasium.vector.VectorEnv) and vec.observation_space.shape == (2, 24)
        assert vec.metadata["autoreset_mode"] is gymnasium.vector.AutoresetMode.NEXT_STEP
        print("ok")
    """)
    path = os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])
    result = subprocess.run([sys.executable, "-c", program], env=dict(os.environ, PYTHONPATH=path),
                            capture_output=True, text=True)
    assert result.stdout.strip() == "ok", result.stderr
