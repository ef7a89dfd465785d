"""The golden reproducibility test: the kxr walk design (with the settings it had at c8590f0) trains its first
iterations exactly as it did then (tests/fixtures/refactor/progress.json, recorded at that commit)."""

import json
from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures" / "refactor"


# Iterations compared: from about iteration 20 on, PPO's updates differ in the last digits between hosts (the
# fixture's CPU and an AVX-512 one: 3.5e-8 relative at iteration 19, 1.3e-5 at 24, then chaotically more), as
# NumPy's AVX-512 atan2 rounded differently from its AVX2 one and kxr's PD prior turned the heading into forces
# (it takes the heading from the quaternion since, which rounds the same on both, but differs from the fixture's
# atan2 in the last bits: docs/cli.md, "Repeating a run"); up to there a change of the design shows at once.
COMPARED_ITERATIONS = 20


def test_the_kxr_walk_trains_its_first_iterations_as_before(tmp_path):
    from spotter.cli import main

    assert (
        main(
            [
                "train",
                "walk/kxr",
                "--iterations",
                str(COMPARED_ITERATIONS),
                "--threads",
                "1",
                "--num-envs",
                "16",
                "--set",
                "eval.every=0",
                "--set",
                "ppo.symmetry=false",  # the design of c8590f0, before the symmetry augmentation
                "--set",
                "skill.rewards.action_smoothness.weight=-0.05",  # and before eq. 2 read the policy's own targets
                "--set",
                "skill.rewards.action_smoothness.params.before_filter=false",
                "--runs",
                str(tmp_path),
                "--name",
                "r",
            ]
        )
        == 0
    )
    rows = [json.loads(line) for line in (tmp_path / "r" / "metrics.jsonl").read_text().splitlines()]
    expected = json.loads((FIXTURES / "progress.json").read_text())["rows"][:COMPARED_ITERATIONS]
    assert len(rows) == len(expected) == COMPARED_ITERATIONS
    for row, old in zip(rows, expected):
        for key, value in old.items():
            assert row[key] == pytest.approx(value, rel=1e-6, abs=1e-9), (row["iteration"], key)
