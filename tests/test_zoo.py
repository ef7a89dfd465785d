"""The model zoo: every committed policy loads, and a short seeded evaluation gives what it gave when the fixture
was recorded (`python scripts/record_zoo_evals.py`), so a change that alters a committed policy's behaviour fails
here. The zoo's `eval.json` files hold the full evaluations (32 episodes) that the README reports."""

import json
import math
import sys
from pathlib import Path

import pytest

from conftest import ROOT, ZOO

sys.path.insert(0, str(ROOT / "scripts"))
FIXTURE = json.loads((Path(__file__).parent / "fixtures" / "zoo_evals.json").read_text())["evals"]


def test_every_zoo_folder_is_complete_and_pinned():
    folders = sorted(p.name for p in ZOO.iterdir() if (p / "checkpoint.pt").is_file())
    assert folders == sorted(FIXTURE)
    for name in folders:
        files = {p.name for p in (ZOO / name).iterdir()}
        assert {"checkpoint.pt", "policy.onnx", "eval.json", "config.toml", "learning_curves.png"} <= files, name
        assert any(f.endswith(".mp4") for f in files), name
        assert json.loads((ZOO / name / "eval.json").read_text())["episodes"] >= 16


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(FIXTURE))
def test_zoo_policy_evaluates_to_its_recorded_numbers(name):
    from record_zoo_evals import short_eval

    got = short_eval(ZOO / name / "checkpoint.pt")
    for key, value in FIXTURE[name].items():
        assert got[key] == pytest.approx(value, rel=1e-6, abs=1e-9) or (math.isnan(value) and math.isnan(got[key])), key


def test_own_robot_results_hold_their_evaluation_and_video():
    # public robots' runs: the evaluation and a video, no checkpoint (the files are not ours to ship)
    for folder in sorted(p for p in (ZOO / "own-robots").iterdir() if p.is_dir()):
        files = {p.name for p in folder.iterdir()}
        assert "eval.json" in files and any(f.endswith(".mp4") for f in files), folder.name
        assert json.loads((folder / "eval.json").read_text())["episodes"] == 32


@pytest.mark.slow
def test_a_zoo_policy_evaluates_to_its_eval_json():
    # the full evaluation the README reports (32 episodes, as its eval.json records), not only the short pin
    from check_zoo import main

    assert main(["jump-kxr"]) == 0
