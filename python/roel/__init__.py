"""roel from Python: the library's BipedalWalker with Gymnasium's conventions (one walker, or N
stepped in one call), POET's terrain encodings, trained agents' skills, and the `roel`
command's training, evaluation and report run in-process with the command's own settings.

    import roel
    env = roel.BipedalWalker(encoding="hardcore", seed=3)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

The compiled half is roel._roel (python/module.cpp); this file adds what Gymnasium users expect
of Python objects (spaces, info dicts, keyword-only reset). Everything else, every setting and
every check, is the C++ library's or the command's: bad input raises roel.Error (a ValueError)
with roel's one-line message.
"""
import os as _os
import sys as _sys
import warnings as _warnings

try:
    import numpy as np
except ImportError as _error:  # a pyenv/venv Python ahead of Debian's on PATH, typically
    raise ImportError(
        f"roel needs numpy, which this Python ({_sys.executable}) does not have: roel's module is built for "
        "Debian's /usr/bin/python3 with python3-numpy (scripts/install-deps.sh). Run /usr/bin/python3, or "
        "`python3` inside the roel checkout (its .python-version selects the system Python under pyenv)."
    ) from _error

from . import _roel
from ._roel import Agent, Encoding, Error

__version__ = _roel.version
__all__ = ["BipedalWalker", "VectorBipedalWalker", "Encoding", "Agent", "Error", "load", "train", "train_dads",
           "report", "run_command", "Box"]

try:  # real Gymnasium spaces and base classes when Gymnasium is installed; plain ones otherwise
    import gymnasium as _gymnasium
    from gymnasium import spaces as _spaces
    from gymnasium.vector import VectorEnv as _VectorBase
    _EnvBase = _gymnasium.Env
except ImportError:
    _gymnasium = None
    _EnvBase = object
    _VectorBase = object


class Box:
    """A box of float32 values, as gymnasium.spaces.Box (used when Gymnasium is not installed)."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        self.dtype = np.dtype(dtype)
        shape = tuple(shape) if shape is not None else np.shape(low)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), shape).copy()
        self.shape = shape
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        return self._rng.uniform(self.low, self.high).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    __contains__ = contains

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def _box(low, high):
    low = np.asarray(low, dtype=np.float32)
    high = np.asarray(high, dtype=np.float32)
    return _spaces.Box(low, high, dtype=np.float32) if _gymnasium else Box(low, high)


def _batched(space, n):
    if _gymnasium:
        return _gymnasium.vector.utils.batch_space(space, n)
    return Box(np.broadcast_to(space.low, (n,) + space.shape), np.broadcast_to(space.high, (n,) + space.shape))


def _observation_space():
    """Gymnasium's BipedalWalker-v3 observation space: angles ±π, speeds ±5, contacts [0, 5], lidar ±1."""
    return _box(_roel.observation_low, _roel.observation_high)


def _action_space():
    return _box([-1.0] * 4, [1.0] * 4)


def _check_options(where, options):
    if options:
        raise Error(f"{where}: key 'options' = {options!r}: expected None or {{}} (the walker takes no reset options)")


class BipedalWalker(_EnvBase):
    """gym's BipedalWalker-v3 on POET's terrain encoding (roel::envs::BipedalWalker), with Gymnasium's API.

    encoding: a preset ("flat", "normal" = gym's walker, "hardcore", "out_of_sample"), a JSON text, a
    dict of encoding fields or a roel.Encoding. seed: the terrain seed; the terrain is fixed per
    environment (POET's niches; gym draws a new one per reset). Resets draw the initial push from a
    stream started from `seed`, restarted by reset(seed=s) and continued by reset().
    Episodes are truncated after `episode_steps` steps (POET's 2000; gym's TimeLimit is 1600).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, encoding="normal", seed=0, episode_steps=2000, render_mode="rgb_array", render_size=(600, 400)):
        if render_mode not in (None, "rgb_array"):
            raise Error(f"roel.BipedalWalker: key 'render_mode' = {render_mode!r}: expected 'rgb_array' or None")
        self._core = _roel.Walker(encoding, seed, episode_steps)
        self.render_mode = render_mode
        self.render_size = tuple(render_size)
        self.observation_space = _observation_space()
        self.action_space = _action_space()
        self.spec = None

    @property
    def encoding(self):
        return self._core.encoding

    @property
    def unwrapped(self):
        return self

    def reset(self, *, seed=None, options=None):
        _check_options("roel.BipedalWalker.reset", options)
        if _gymnasium:
            super().reset(seed=seed)  # Gymnasium's own np_random, for wrappers that use it
        return self._core.reset(seed), {}

    def step(self, action):
        obs, reward, terminated, truncated = self._core.step(action)
        return obs, reward, terminated, truncated, {}

    def render(self):
        """The current frame as gym draws it, an RGB array (height, width, 3) of uint8."""
        if self.render_mode is None:
            _warnings.warn("roel.BipedalWalker.render: render_mode is None (pass render_mode='rgb_array')")
            return None
        width, height = self.render_size
        return self._core.render(width, height)

    def close(self):
        pass

    def __repr__(self):
        return f"roel.BipedalWalker({self.encoding.name}, seed={self._core.seed})"


class VectorBipedalWalker(_VectorBase):
    """N BipedalWalkers stepped in one call on numpy arrays, as Gymnasium's vector environments.

    Walker i has terrain seed seed + i; reset(seed=s) seeds walker i's resets with s + i. The loop
    over walkers is C++ (on `threads` threads; results do not depend on it), so a step does no
    Python work per walker. autoreset_mode: "next_step" (Gymnasium's default: the step after an
    episode's end resets that walker and returns reward 0, both flags False) or "same_step" (the
    ending step resets at once; infos["final_obs"] / infos["_final_obs"] hold the last observation).
    """

    def __init__(self, num_envs, encoding="normal", seed=0, episode_steps=2000, autoreset_mode="next_step", threads=1,
                 render_mode="rgb_array", render_size=(600, 400)):
        self._core = _roel.VectorWalker(num_envs, encoding, seed, episode_steps, autoreset_mode, threads)
        self.num_envs = num_envs
        self.single_observation_space = _observation_space()
        self.single_action_space = _action_space()
        self.observation_space = _batched(self.single_observation_space, num_envs)
        self.action_space = _batched(self.single_action_space, num_envs)
        self.autoreset_mode = autoreset_mode
        mode = autoreset_mode
        if _gymnasium and hasattr(_gymnasium.vector, "AutoresetMode"):
            mode = _gymnasium.vector.AutoresetMode.NEXT_STEP if autoreset_mode == "next_step" else \
                _gymnasium.vector.AutoresetMode.SAME_STEP
        self.metadata = {"autoreset_mode": mode, "render_modes": ["rgb_array"], "render_fps": 50}
        self.render_mode = render_mode
        self.render_size = tuple(render_size)
        self.spec = None

    @property
    def unwrapped(self):
        return self

    def reset(self, *, seed=None, options=None):
        _check_options("roel.VectorBipedalWalker.reset", options)
        return self._core.reset(seed), {}

    def step(self, actions):
        obs, rewards, terminated, truncated, final_obs, final_mask = self._core.step(actions)
        infos = {}
        if final_mask is not None and final_mask.any():
            # Gymnasium's same-step layout: object arrays with an entry for each walker that ended.
            finals = np.empty(self.num_envs, dtype=object)
            final_infos = np.empty(self.num_envs, dtype=object)
            for i in np.flatnonzero(final_mask):
                finals[i] = final_obs[i]
                final_infos[i] = {}
            infos = {"final_obs": finals, "_final_obs": final_mask, "final_info": final_infos, "_final_info": final_mask}
        return obs, rewards, terminated, truncated, infos

    def render(self, index=0):
        """Walker `index`'s current frame, an RGB array (height, width, 3) of uint8."""
        width, height = self.render_size
        return self._core.render(index, width, height)

    def close(self, **kwargs):
        pass

    def __repr__(self):
        return f"roel.VectorBipedalWalker({self.num_envs})"


def load(run_dir, pair=None, seed=0):
    """The agent of a trained run (roel train / roel dads), an exported models/ entry or a stage's
    final/ directory: ROEL's oldest active pair by default, or `pair`. Sampled actions draw from
    the stream of `seed`."""
    return Agent(_os.fspath(run_dir), pair, seed)


def _arguments(options, dotted=None):
    """Command-line arguments from keyword options: `checkpoint_every=2` is `--checkpoint-every 2`,
    a True flag `--flag`; `dotted={"poet": {"iterations": 3}}` is `--poet.iterations 3`."""
    args = []

    def values(value):
        if isinstance(value, bool):
            return ["true" if value else "false"]
        if isinstance(value, (list, tuple)):
            return [str(v) for v in value]
        return [_os.fspath(value) if isinstance(value, _os.PathLike) else str(value)]

    for key, value in options.items():
        if value is None or value is False:
            continue
        name = "--" + key.replace("_", "-")
        args += [name] if value is True else [name] + values(value)
    for prefix, settings in (dotted or {}).items():
        for key, value in (settings or {}).items():
            args += [f"--{prefix}.{key}"] + values(value)
    return args


def train(run_dir, *, resume=False, progress=None, poet=None, dads=None, terrain=None, **options):
    """A ROEL run (`roel train`): start one in `run_dir`, or continue it with resume=True.

    The settings are the command's: `poet={"iterations": 4}` is --poet.iterations 4, `dads` the
    --dads.* and `terrain` the --terrain.* options; other keywords are its other options
    (config="configs/quick.toml", seed=1, threads=2, learner="es"). `progress(line, done, total)` is
    called after every iteration with its metrics line. Returns `run_dir`."""
    args = ["train", "--run-dir", _os.fspath(run_dir)]
    args += _arguments(dict(options, resume=resume), {"poet": poet, "dads": dads, "terrain": terrain})
    _roel.train(args, progress)
    return run_dir


def train_dads(run_dir, *, resume=False, progress=None, dads=None, **options):
    """A DADS or DADS-DR run (`roel dads`): steps=..., encoding=..., domain_randomization=True with
    from_run=..., checkpoint_every=..., seed=..., threads=...; `dads` the --dads.* settings.
    `progress(line, done, total)` after every chunk. Returns `run_dir`."""
    args = ["dads", "--run-dir", _os.fspath(run_dir)]
    args += _arguments(dict(options, resume=resume), {"dads": dads})
    _roel.dads(args, progress)
    return run_dir


def train_sac(run_dir, *, resume=False, progress=None, sac=None, **options):
    """SAC on the extrinsic reward (`roel sac`): steps=..., encoding=..., eval_every=...,
    eval_episodes=..., final_episodes=..., seed=..., threads=...; from_run=... with skill=...
    fine-tunes a trained skill; `sac` the --sac.* settings (defaults: SB3 zoo's for
    BipedalWalker-v3). `progress(line, done, total)` after every learning-curve point, whose
    line holds its "evaluation". Returns `run_dir`."""
    args = ["sac", "--run-dir", _os.fspath(run_dir)]
    args += _arguments(dict(options, resume=resume), {"sac": sac})
    _roel.sac(args, progress)
    return run_dir


def report(run_dir, out=None, **options):
    """`roel report`: a static HTML page of the run; returns the path of its index.html."""
    args = ["report", "--run-dir", _os.fspath(run_dir)] + _arguments(dict(options, out=out))
    _roel.run_command(args)
    return _os.path.join(_os.fspath(out) if out is not None else _os.path.join(_os.fspath(run_dir), "report"), "index.html")


def run_command(args):
    """Any `roel` subcommand in-process, with its command-line arguments, e.g.
    run_command(["select", "--run-dir", "runs/quick", "--task", "extrinsic", "--fine-tune", "20"])."""
    return _roel.run_command([_os.fspath(a) if isinstance(a, _os.PathLike) else str(a) for a in args])
