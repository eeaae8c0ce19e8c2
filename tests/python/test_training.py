"""Training from Python: ROEL, DADS and SAC runs with the command's settings, resumed, loaded, used."""
import json
import shutil

import numpy as np
import pytest

import roel
from conftest import QUICK, TINY_DADS


def metrics(run_dir):
    return [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]


def test_a_roel_run_reports_progress_after_every_iteration(roel_run):
    run_dir, calls = roel_run
    assert [(done, total) for _, done, total in calls] == [(1, 3), (2, 3), (3, 3)]
    assert [line["iteration"] for line, _, _ in calls] == [0, 1, 2]
    assert len(metrics(run_dir)) == 3
    assert json.loads((run_dir / "config.json").read_text())["dads"]["skills"] == 4


def test_a_roel_run_resumes_and_extends(tmp_path):
    run_dir = tmp_path / "roel"
    roel.train(run_dir, config=QUICK, dads=TINY_DADS, poet={"iterations": 2}, threads=1)
    calls = []
    roel.train(run_dir, resume=True, poet={"iterations": 3}, threads=1, progress=lambda l, d, t: calls.append((d, t)))
    assert calls == [(3, 3)]
    assert [line["iteration"] for line in metrics(run_dir)] == [0, 1, 2]


def test_a_progress_callback_that_raises_stops_the_run_after_a_checkpoint(tmp_path):
    run_dir = tmp_path / "roel"

    def stop(line, done, total):
        if done == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        roel.train(run_dir, config=QUICK, dads=TINY_DADS, poet={"iterations": 2}, threads=1, progress=stop)
    assert len(metrics(run_dir)) == 1
    roel.train(run_dir, resume=True, threads=1)
    assert len(metrics(run_dir)) == 2


def test_bad_settings_raise_roel_error_with_the_commands_message(tmp_path):
    with pytest.raises(roel.Error, match="key 'capacity' = 0"):
        roel.train(tmp_path / "a", poet={"capacity": 0})
    with pytest.raises(roel.Error, match="dads.variance"):
        roel.train_dads(tmp_path / "b", dads={"variance": "wide"})
    with pytest.raises(roel.Error, match="poet.iteratons"):
        roel.train(tmp_path / "c", poet={"iteratons": 3})
    roel.train(tmp_path / "d", config=QUICK, dads=TINY_DADS, poet={"iterations": 1}, threads=1)
    with pytest.raises(roel.Error, match="already holds a run"):
        roel.train(tmp_path / "d", config=QUICK, dads=TINY_DADS, poet={"iterations": 1}, threads=1)


def test_a_dads_run_reports_progress_per_chunk(dads_run):
    run_dir, calls = dads_run
    assert calls == [(1, 2), (2, 2)]
    assert metrics(run_dir)[-1]["steps_done"] == 2


def test_a_loaded_roel_agent_acts_per_skill(roel_run):
    run_dir, _ = roel_run
    agent = roel.load(run_dir)
    assert agent.label == "ROEL" and agent.pair == 0 and agent.skills == 4
    obs, _ = roel.BipedalWalker().reset(seed=0)
    a = agent.action(obs, 2)
    assert a.shape == (4,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
    np.testing.assert_array_equal(a, agent.action(obs, 2))
    assert not np.array_equal(a, agent.action(obs, 3))
    batch = agent.action(np.stack([obs, obs, obs]), [0, 2, 3])
    assert batch.shape == (3, 4)
    np.testing.assert_allclose(batch[1], a, rtol=1e-6)
    sampled = roel.load(run_dir, seed=1).action(obs, 2, deterministic=False)
    np.testing.assert_array_equal(sampled, roel.load(run_dir, seed=1).action(obs, 2, deterministic=False))
    assert not np.array_equal(sampled, a)


def test_an_agent_drives_the_walker(dads_run):
    run_dir, _ = dads_run
    agent = roel.load(run_dir)
    assert agent.label == "DADS" and agent.pair is None

    def drive(skill):
        env = roel.BipedalWalker(episode_steps=20)
        obs, _ = env.reset(seed=0)
        seen = [obs]
        for _ in range(20):
            obs, reward, terminated, truncated, _ = env.step(agent.action(obs, skill))
            seen.append(obs)
            if terminated or truncated:
                break
        assert truncated or terminated  # the 20-step limit ends an episode at the latest
        return np.stack(seen)

    one = drive(1)
    np.testing.assert_array_equal(one, drive(1))  # the same skill from the same reset: the same episode
    assert not np.array_equal(one, drive(2))  # another skill drives the walker another way


def test_loading_refuses_what_is_not_a_run(tmp_path, roel_run):
    with pytest.raises(roel.Error, match="not a run directory"):
        roel.load(tmp_path)
    with pytest.raises(roel.Error, match="key 'pair' = 99"):
        roel.load(roel_run[0], pair=99)
    with pytest.raises(roel.Error, match="key 'skill' = 7"):
        roel.load(roel_run[0]).action(np.zeros(24, np.float32), 7)


def test_other_subcommands_run_in_process(tmp_path, dads_run):
    # SAC fine-tuning of a chosen skill, exactly as `roel select --fine-tune` does it.
    out = tmp_path / "select"
    roel.run_command(["select", "--run-dir", dads_run[0], "--task", "extrinsic", "--encoding", "flat",
                      "--episodes", "1", "--fine-tune", "1", "--out", out])
    assert json.loads((out / "selection.json").read_text())["fine_tuning"]
    with pytest.raises(roel.Error, match="subcommand"):
        roel.run_command(["fly"])


def test_an_exported_agent_loads_like_a_models_entry(experiment):
    final = experiment / "roel" / "final"  # evaluation.safetensors + config.json, as models/ holds
    assert (final / "evaluation.safetensors").exists()
    agent = roel.load(final)
    evaluated = json.loads((final / "config.json").read_text())["evaluated_pair"]
    assert agent.label == "ROEL" and agent.pair == evaluated and agent.skills == 4
    assert agent.action(np.zeros(24, np.float32), 1).shape == (4,)
    assert roel.load(experiment / "dads" / "final").label == "DADS"


def test_a_run_stopped_before_its_first_checkpoint_resumes_with_its_own_seed(tmp_path):
    # configs/quick.toml has seed 1, the flag's default is 0: the resumed run must build its
    # initial agent from the run's seed, or it is another run.
    straight, stopped = tmp_path / "straight", tmp_path / "stopped"
    roel.train(straight, config=QUICK, dads=TINY_DADS, poet={"iterations": 1}, threads=1)
    roel.train(stopped, config=QUICK, dads=TINY_DADS, poet={"iterations": 1}, threads=1)
    shutil.rmtree(stopped / "checkpoints")
    (stopped / "metrics.jsonl").unlink()  # as if killed after config.json, before the first checkpoint
    roel.train(stopped, resume=True, threads=1)
    assert [p["score"] for p in metrics(stopped)[0]["pairs"]] == [p["score"] for p in metrics(straight)[0]["pairs"]]


TINY_SAC = {"hidden": [32, 32], "buffer_size": 2000, "batch_size": 32, "train_freq": 20, "gradient_steps": 2,
            "learning_starts": 100}


def test_a_sac_run_resumed_from_python_equals_one_straight_run(tmp_path):
    common = dict(sac=TINY_SAC, eval_every=100, eval_episodes=2, final_episodes=2, episode_steps=60, threads=1)
    calls = []
    roel.train_sac(tmp_path / "straight", steps=300, progress=lambda l, d, t: calls.append((l["evaluation"]["episodes"], d, t)),
                   **common)
    assert calls == [(2, 5, 15), (2, 10, 15), (2, 15, 15)]
    roel.train_sac(tmp_path / "parts", steps=100, **common)
    roel.train_sac(tmp_path / "parts", resume=True, steps=300, threads=1)
    assert metrics(tmp_path / "parts") == metrics(tmp_path / "straight")
    final = json.loads((tmp_path / "straight" / "evaluation.json").read_text())
    assert final["environment_steps"] == 300 and len(final["final"]["returns"]) == 2


def test_bad_sac_settings_raise_roel_error(tmp_path):
    with pytest.raises(roel.Error, match="batch_size"):
        roel.train_sac(tmp_path / "a", sac={"batch_size": 0})
    with pytest.raises(roel.Error, match="from-run"):
        roel.train_sac(tmp_path / "b", skill=1)
