"""`spotter report`: the experiments' tables and figures in one Markdown file, with the machine and dates."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from spotter.errors import SpotterError
from spotter.files import atomic_write_text


def write_report(root: Path, run_missing: bool = False) -> Path:
    from spotter.experiments import EXPERIMENTS

    sections, missing = [], []
    for name in EXPERIMENTS:
        result = root / name / "results.json"
        if not result.is_file() and run_missing:
            print(f"running spotter experiment {name} --out {root}", flush=True)
            cmd = [sys.executable, "-m", "spotter.cli", "experiment", name, "--out", str(root)]
            if subprocess.run(cmd).returncode != 0:
                raise SpotterError(f"experiment {name} failed")
        if not result.is_file():
            missing.append(name)
            continue
        sections.append(_section(name, json.loads(result.read_text())))
    if not sections:
        raise SpotterError(f"no experiment results under {root}; run `spotter experiment NAME` or --run-missing")
    head = [
        "# Spotter experiments",
        "",
        f"Report written {time.strftime('%Y-%m-%d %H:%M %Z')} from the results under `{root}`.",
        "",
    ]
    if missing:
        head += [f"Not run yet: {', '.join(missing)} (`spotter experiment NAME`).", ""]
    out = root / "report.md"
    atomic_write_text(out, "\n".join(head + sections) + "\n")
    return out


def _budget_words(meta: dict) -> str:
    """The training budget an experiment's policies had: its flags', the preset's, or (results written before the
    presets budgeted iterations) a number of minutes."""
    if "train_minutes_budget" in meta:
        return f"a budget of {meta['train_minutes_budget']:g} min"
    from spotter.config.run import BudgetConfig
    from spotter.experiments.common import describe_budget

    budget = meta.get("train_budget")
    return describe_budget(BudgetConfig(**budget)) if budget else "the preset's budget"


def _section(name: str, r: dict) -> str:
    from spotter.experiments.common import ExperimentResult

    res = ExperimentResult(r["experiment"], r["title"], r["columns"], r["rows"], r["notes"], r["figures"])
    meta = r.get("meta", {})
    lines = [f"## {name}: {r['title']}", ""]
    lines.append(
        f"Run {meta.get('date', '?')} on {meta.get('machine', '?')} (MuJoCo {meta.get('mujoco', '?')}, torch "
        f"{meta.get('torch', '?')}); {meta.get('wall_s', '?')} s of wall time; "
        + (
            f"the trained policy or run given: `{meta['policy_given']}`."
            if meta.get("policy_given")
            else f"policies trained (or reused) with {_budget_words(meta)}."
        )
    )
    lines += ["", res.markdown(), ""]
    lines += [f"- {n}" for n in r["notes"]]
    lines.append("")
    for fig in r["figures"]:
        lines.append(f"![{fig}]({name}/{fig})" if fig.endswith(".png") else f"[{fig}]({name}/{fig})")
    lines.append("")
    return "\n".join(lines)
