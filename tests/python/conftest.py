"""Shared fixtures of the Python tests (run by ctest as `python`: PYTHONPATH = <build>/python)."""
import os
import pathlib

import pytest

import roel

# The command's tiny settings (tests/command/end_to_end.sh): seconds per run.
TINY_DADS = {"skills": 4, "hidden": [32, 32], "collect_steps": 100, "gradient_steps": 4, "batch_size": 32,
             "replay_capacity": 500, "evaluation_episodes": 1}
SOURCE_DIR = pathlib.Path(__file__).resolve().parents[2]
QUICK = SOURCE_DIR / "configs" / "quick.toml"


@pytest.fixture(scope="session")
def roel_run(tmp_path_factory):
    """A tiny ROEL run of 3 iterations (reproduction at iteration 2), trained from Python, with the
    progress callback's calls."""
    run_dir = tmp_path_factory.mktemp("runs") / "roel"
    calls = []
    roel.train(run_dir, config=QUICK, dads=TINY_DADS, poet={"iterations": 3}, threads=2,
               progress=lambda line, done, total: calls.append((line, done, total)))
    return run_dir, calls


@pytest.fixture(scope="session")
def dads_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("runs") / "dads"
    calls = []
    roel.train_dads(run_dir, steps=2, checkpoint_every=1, dads=TINY_DADS, threads=1,
                    progress=lambda line, done, total: calls.append((done, total)))
    return run_dir, calls


@pytest.fixture(scope="session")
def experiment(tmp_path_factory):
    """A tiny `roel experiment` (ROEL, DADS, DADS-DR, evaluation, renders): its stages' final/
    directories are exported agents, as models/ entries are."""
    root = tmp_path_factory.mktemp("runs") / "experiment"
    roel.run_command(["experiment", "--config", SOURCE_DIR / "tests" / "support" / "tiny_experiment.toml",
                      "--run-dir", root, "--threads", "2"])
    return root

