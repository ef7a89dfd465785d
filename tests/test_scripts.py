"""The benchmark scripts under `scripts/` that a claim in docs/results.md names run end to end on tiny budgets (the
claims themselves come from their full runs; these keep the scripts from rotting)."""

import json
import subprocess
import sys

import pytest

from conftest import ROOT

SCRIPTS = ROOT / "scripts"


def run_script(name: str, *args: str, cwd=None) -> str:
    out = subprocess.run(
        [sys.executable, str(SCRIPTS / name), *args], capture_output=True, text=True, cwd=cwd or ROOT, timeout=600
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def test_baseline_push_benchmark_tabulates_each_direction(tmp_path):
    cells = tmp_path / "cells.json"
    text = run_script(
        "baseline_push_benchmark.py",
        *("--robot", "kxr", "--speed", "0.1", "--force", "3", "--first", "1.0", "--times", "1", "--after", "0.5"),
        *("--json", str(cells)),
    )
    data = json.loads(cells.read_text())
    assert len(data["cells"]) == 3 and "kxr at 0.1 m/s" in text  # backward, swing side, support side


@pytest.mark.slow
def test_calibration_benchmark_compares_both_methods(tmp_path):
    text = run_script(
        "calibration_benchmark.py",
        *("--robot", "kxr", "--speed", "0.1", "--duration", "1.0", "--budget", "4", "--out", str(tmp_path)),
    )
    assert "random" in text and "cma" in text
    assert (tmp_path / "real.csv").is_file() and (tmp_path / "hidden.json").is_file()


@pytest.mark.slow
def test_learning_benchmark_trains_both_variants_and_reevaluate_reads_their_checkpoints(tmp_path):
    text = run_script(
        "learning_benchmark.py",
        *("--iterations", "2", "--runs", str(tmp_path), "--episodes", "1", "--eval-every", "100"),
        *("--", "--set", "env.num_envs=8", "--set", "checkpoint_every=1"),
    )
    runs = sorted(p for p in tmp_path.iterdir() if (p / "checkpoints").is_dir())
    assert len(runs) == 2 and text.count("\n|") >= 3  # the curriculum run and plain PPO's, in one table
    lines = run_script("reevaluate.py", str(runs[0]), "--every", "1", "--episodes", "1").strip().splitlines()
    assert lines and all("success_rate" in json.loads(line) for line in lines)


def test_seed_sweep_counts_the_seeds_that_met_the_target_and_their_samples(tmp_path):
    def run(name, seed, met_at):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "config.toml").write_text(f'preset = "walk/kxr"\nseed = {seed}\n\n[ppo]\nseed = 99\n')
        rows = [
            {"iteration": it, "env_steps": it * 3072, "wall_s": it * 0.6, "meets_target": it >= met_at,
             "failed": [] if it >= met_at else ["steps"]}
            for it in (50, 100, 150)
        ]
        (folder / "evals.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
        return str(folder)

    runs = [run("a", 2, 100), run("b", 0, 50), run("c", 1, 999)]
    out = tmp_path / "sweep.json"
    text = run_script("seed_sweep.py", "--collect", *runs, "--json", str(out))
    data = json.loads(out.read_text())
    assert [r["seed"] for r in data["rows"]] == [0, 1, 2]  # the run's own seed, not PPO's
    assert data["summary"] == {
        "seeds": 3, "met": 2, "median_env_steps_to_target": (50 + 100) / 2 * 3072, "worst_env_steps_to_target": 307200
    }
    assert "2 of 3 seeds met the target" in text and "| c | 1 | no |" in text
    bad = subprocess.run(
        [sys.executable, str(SCRIPTS / "seed_sweep.py"), "walk/kxr", "--seeds", "a-b"], capture_output=True, text=True
    )
    assert bad.returncode == 2 and "--seeds takes numbers" in bad.stderr


@pytest.mark.slow
def test_seed_sweep_trains_each_seed_and_tabulates_them(tmp_path):
    text = run_script(
        "seed_sweep.py",
        *("walk/kxr", "--seeds", "3,5", "--runs", str(tmp_path), "--json", str(tmp_path / "sweep.json")),
        *("--", "--iterations", "2", "--set", "env.num_envs=8", "--set", "eval.every=2", "--set", "eval.episodes=1"),
    )
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert [r["seed"] for r in data["rows"]] == [3, 5] and data["summary"]["seeds"] == 2
    assert all(r["evaluations"] >= 1 and r["last_iteration"] == 2 for r in data["rows"]) and "walk-kxr-s3" in text


def test_seed_sweep_reads_runs_that_recorded_the_target_under_its_old_key(tmp_path):
    folder = tmp_path / "old"
    folder.mkdir()
    (folder / "config.toml").write_text("seed = 4\n")
    rows = [{"iteration": 50, "env_steps": 153600, "meets_walk_target": False}, {"iteration": 100, "env_steps": 307200, "meets_walk_target": True}]
    (folder / "evals.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    out = tmp_path / "sweep.json"
    run_script("seed_sweep.py", "--collect", str(folder), "--json", str(out))
    assert json.loads(out.read_text())["rows"][0]["first_env_steps"] == 307200
