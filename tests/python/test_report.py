"""`roel report`: a static page of a run, loaded in headless Chromium."""
import json
import os
import re
import shutil
import subprocess

import pytest

import roel

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
# This machine's network is closed: without these flags Chromium tries Google's hosts at start.
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--allow-file-access-from-files"]


def admitted(run_dir):
    lines = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    return len(lines[0]["pairs"]) + sum(len(l.get("reproduction", {}).get("admitted", [])) for l in lines)


def chromium(tmp_path, *args):
    profile = tmp_path / "chromium-profile"
    result = subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def test_the_report_of_a_roel_run_shows_its_tree_in_chromium(tmp_path, roel_run):
    run_dir, _ = roel_run
    page = roel.report(run_dir, out=tmp_path / "report", steps=40, frames=3)
    assert os.path.exists(page)
    url = "file://" + os.path.abspath(page)
    dom = chromium(tmp_path, "--dump-dom", url)
    nodes = re.findall(r'<div class="env-node (?:active|archived)"', dom)
    assert len(nodes) == admitted(run_dir) >= 2  # the flat start and its admitted children
    assert 'id="curves"' in dom and "<svg" in dom
    images = re.findall(r'<img[^>]+src="([^"]+)"', dom)
    assert images and all((tmp_path / "report" / src).exists() for src in images)
    assert any(src.startswith("img/skills_pair_") for src in images)
    shot = tmp_path / "report.png"
    chromium(tmp_path, f"--screenshot={shot}", "--window-size=1400,1800", url)
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 20000


def test_the_report_of_a_dads_run_has_its_curves_and_skills(tmp_path, dads_run):
    page = roel.report(dads_run[0], out=tmp_path / "report", steps=20, frames=2, no_gif=True)
    html = open(page).read()
    assert "DADS run" in html and "intrinsic_reward" in html and "img/skills_DADS" in html
    assert '<div class="env-node' not in html


def test_a_run_still_going_is_reported_as_far_as_it_got(tmp_path, roel_run):
    run_dir = tmp_path / "going"
    shutil.copytree(roel_run[0], run_dir)
    lines = (run_dir / "metrics.jsonl").read_text().splitlines(keepends=True)
    (run_dir / "metrics.jsonl").write_text("".join(lines[:2]) + lines[2][:40])  # the third line being written
    html = open(roel.report(run_dir, out=tmp_path / "report", steps=20, frames=2, no_gif=True)).read()
    assert "iteration 2 of 3 (not finished" in html and "2 metrics lines read" in html
    assert len(re.findall(r'<div class="env-node', html)) == 1  # no reproduction logged yet


def test_report_refuses_a_directory_without_a_run(tmp_path):
    with pytest.raises(roel.Error, match="not a run directory"):
        roel.report(tmp_path)


def test_the_report_of_an_experiment_shows_its_roel_stage_and_the_evaluation_figures(experiment, tmp_path):
    html = open(roel.report(experiment, steps=20, frames=2, no_gif=True)).read()
    assert (experiment / "report" / "index.html").exists()
    assert 'id="evaluation"' in html
    for figure in ("figure3.png", "figure4.png"):
        assert f'src="img/{figure}"' in html and (experiment / "report" / "img" / figure).exists()
    assert len(re.findall(r'<div class="env-node', html)) == admitted(experiment / "roel" / "run")
