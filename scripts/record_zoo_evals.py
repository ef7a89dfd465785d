"""Record what each model-zoo policy gives on a short, seeded evaluation (2 episodes of 2 s, seed 7), the
fixture `tests/test_zoo.py` compares with: a change of the simulation, rewards or observation that alters a
committed policy's behaviour then fails a test instead of passing unnoticed.

    python scripts/record_zoo_evals.py          # writes tests/fixtures/zoo_evals.json
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "tests" / "fixtures" / "zoo_evals.json"
EPISODES, DURATION_S, SEED = 2, 2.0, 7


def short_eval(checkpoint: Path) -> dict:
    from spotter.evaluate import evaluate
    from spotter.train.checkpoint import load_policy

    policy = load_policy(str(checkpoint))
    result = evaluate(
        policy, policy.robot, policy.task, policy.eval_command(), episodes=EPISODES, duration_s=DURATION_S, seed=SEED
    )
    return {k: v for k, v in result.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def main() -> None:
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    evals = {p.parent.name: short_eval(p) for p in sorted((ROOT / "zoo").glob("*/checkpoint.pt"))}
    FIXTURE.write_text(json.dumps({"commit": commit.stdout.strip(), "evals": evals}, indent=1, sort_keys=True) + "\n")
    print(f"wrote {FIXTURE} ({len(evals)} policies)")


if __name__ == "__main__":
    main()
