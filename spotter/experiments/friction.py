"""friction: both controllers walk on flat ground over a sweep of sole friction (the seed's Fig. 2, KXR in
high-friction socks with rubber dots: the model-based controller "failed to walk because of the friction coefficients
being different with its pre-tuned value", the learned one walked on). Nothing else changes: no pipes, no pushes.

At each friction coefficient (a geometric sweep from --low to --high, and the model's own value, which the
capture-point controller's model assumes and the learned walk was trained on) each controller walks --seeds times for
--duration s at its speed, every walk from the home pose with N(0, 1 deg) on each joint (the walks of a point differ
by that only). Reported per controller and friction: falls, the net forward distance per walk (falls included, up to
the fall), and the feet's slip while on the floor (m/s, the walks that did not fall). `--spin` gives the soles
torsional and rolling friction that act (condim 6) and scale with the sliding one, as rubber dots resist a turning
foot. `--swing-height` lowers the capture-point controller's swing apex (a share of its tuned height): a swing foot
that scuffs the floor slides on slippery soles and catches on grippy ones.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from spotter.config.tree import checked
from spotter.errors import SpotterError
from spotter.experiments.common import ExperimentResult, ExperimentSetup, policy_for, policy_note
from spotter.sim.terrain import contact_friction, with_sole_friction

INITIAL_NOISE_DEG = 1.0  # as `spotter eval` starts its episodes


@dataclass
class Settings(ExperimentSetup):
    robot: str = checked("kxr", help="built-in robot (kxr, jaxon, atlas) or an MJCF/URDF file (default kxr)")
    low: float = checked(0.2, gt=0, help="lowest sliding friction of the sweep (default 0.2)")
    high: float = checked(2.0, gt=0, help="highest sliding friction of the sweep (default 2.0)")
    points: int = checked(7, ge=2, help="friction values from --low to --high, geometrically spaced (default 7)")
    seeds: int = checked(3, gt=0, help="walks per controller and friction (default 3)")
    spin: bool = checked(False, help="also torsional and rolling sole friction, scaled with the sliding one")
    speed: float | None = checked(
        None, gt=0, help="capture-point controller's forward speed [m/s] (default: the robot's benchmark speed)"
    )
    learned_speed: float | None = checked(
        None, gt=0, help="learned policy's forward speed [m/s] (default: its evaluation command's)"
    )
    duration: float = checked(20.0, gt=0, help="seconds per walk (default 20)")
    swing_height: float = checked(
        1.0, gt=0, help="capture-point controller's swing apex as a share of its tuned height (default 1)"
    )
    seed: int = checked(0, help="seed of the first walk's initial joint noise")

    def __post_init__(self) -> None:  # checked when the flags are read, before any training or walking
        if not self.low < self.high:
            raise SpotterError(f"--low {self.low:g} must be below --high {self.high:g}")


def sweep(settings: Settings, nominal: float) -> list[float]:
    """The friction values walked: `points` geometrically spaced from `low` to `high`, and `nominal`."""
    values = np.geomspace(settings.low, settings.high, settings.points)
    return sorted({round(float(v), 3) for v in values} | {round(nominal, 3)})


def baseline_walks(robot, speed: float, settings: Settings) -> list[dict]:
    from spotter.baseline.simulate import walk
    from spotter.baseline.walker import CapturePointWalker

    tuned = CapturePointWalker(robot).config
    config = replace(tuned, step_height=tuned.step_height * settings.swing_height)
    walks = []
    for k in range(settings.seeds):
        r = walk(
            robot,
            speed,
            settings.duration,
            config=config,
            initial_noise_deg=INITIAL_NOISE_DEG,
            seed=settings.seed + k,
        )
        walks.append({"fell": bool(r.falls), "distance_m": r.distance_m, "slip_m_per_s": r.gait["foot_slip_m_per_s"]})
    return walks


def learned_walks(policy, task, robot, speed: float, settings: Settings) -> list[dict]:
    from spotter.evaluate import rollout_episodes, with_initial_noise

    overrides = {"robustness": with_initial_noise(None, INITIAL_NOISE_DEG)}
    command = (speed, 0.0, 0.0)
    ep = rollout_episodes(policy, robot, task, command, settings.seeds, settings.duration, settings.seed, overrides)
    return [
        {"fell": not bool(ep["survived"][i]), "distance_m": float(ep["dx"][i]), "slip_m_per_s": float(ep["slip"][i])}
        for i in range(settings.seeds)
    ]


def summarize(walks: list[dict]) -> dict:
    standing = [w["slip_m_per_s"] for w in walks if not w["fell"] and w["slip_m_per_s"] is not None]
    return {
        "walks": len(walks),
        "falls": sum(w["fell"] for w in walks),
        "distance_m": float(np.mean([w["distance_m"] for w in walks])),
        "slip_m_per_s": float(np.mean(standing)) if standing else None,
    }


def plot_sweep(table: dict[str, dict[float, dict]], nominal: float, out: Path, title: str) -> Path:
    """Falls, distance and slip against the sole friction, one line per controller, the model's value marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    from spotter.files import save_figure

    fig, axes = plt.subplots(1, 3, figsize=(10.0, 3.2))
    panels = (
        ("falls", "falls [share of walks]"),
        ("distance_m", "distance per walk [m]"),
        ("slip_m_per_s", "slip [m/s]"),
    )
    for ax, (key, label) in zip(axes, panels):
        for ctrl, rows in table.items():
            mu = sorted(rows)
            y = [
                rows[m]["falls"] / rows[m]["walks"]
                if key == "falls"
                else (rows[m][key] if rows[m][key] is not None else np.nan)
                for m in mu
            ]
            ax.plot(mu, y, "o-", label=ctrl)
        ax.axvline(nominal, color="0.5", linestyle="--", linewidth=1, label=f"the model's {nominal:g}")
        ax.set_xscale("log")
        ticks = [t for t in (0.1, 0.2, 0.5, 1.0, 2.0, 5.0) if min(nominal, *mu) <= t <= max(nominal, *mu)]
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("sole friction (sliding)")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out)


def run(settings: Settings, out: Path) -> ExperimentResult:
    from spotter.skills.walk import baseline_speed
    from spotter.train.checkpoint import load_policy

    full = settings.load_robot()
    nominal = contact_friction(full)
    frictions = sweep(settings, nominal)
    policy = load_policy(str(ckpt := policy_for(settings)))
    task = settings.policy_task(policy)
    speeds = {
        "capture point": settings.speed if settings.speed is not None else baseline_speed(full),
        "learned": settings.learned_speed
        if settings.learned_speed is not None
        else float(policy.infos.get("eval_command", [baseline_speed(full)])[0]),
    }
    table: dict[str, dict[float, dict]] = {"capture point": {}, "learned": {}}
    per_walk: dict[str, dict[str, list[dict]]] = {"capture point": {}, "learned": {}}
    for mu in frictions:
        walks = {
            "capture point": baseline_walks(
                with_sole_friction(full, mu, settings.spin), speeds["capture point"], settings
            ),
            "learned": learned_walks(
                policy, task, with_sole_friction(policy.robot, mu, settings.spin), speeds["learned"], settings
            ),
        }
        for ctrl, w in walks.items():
            table[ctrl][mu] = summarize(w)
            per_walk[ctrl][f"{mu:g}"] = w
    rows = [
        [ctrl, mu, speeds[ctrl], s["walks"], s["falls"], s["distance_m"], s["slip_m_per_s"]]
        for ctrl, by_mu in table.items()
        for mu, s in sorted(by_mu.items())
    ]
    notes = [
        f"{settings.robot}: flat ground, {settings.seeds} walks of up to {settings.duration:g} s per controller and "
        f"friction, each from home with N(0, {INITIAL_NOISE_DEG:g} deg) per joint; the model's own sole friction "
        f"{nominal:g} is what the capture-point controller assumes and the learned walk was trained on.",
        "distance: net forward metres per walk, up to its fall; slip: the feet's speed while on the floor, over "
        "the walks that did not fall (- where every walk fell).",
        f"capture-point controller's swing apex {settings.swing_height:g} x its tuned height.",
        (
            "torsional and rolling friction scaled with the sliding one, acting (condim 6)"
            if settings.spin
            else "sliding friction only (MuJoCo's point contacts: no torsional or rolling friction)"
        ),
        policy_note(ckpt, task),
    ]
    figure = plot_sweep(
        table, nominal, out / "friction_sweep.png", f"{settings.robot}: walking at other sole frictions"
    )
    return ExperimentResult(
        name="friction",
        figures=[figure.name],
        title=f"Sole friction sweep on flat ground ({settings.robot})",
        columns=["controller", "friction", "speed cmd [m/s]", "walks", "falls", "distance [m]", "slip [m/s]"],
        rows=rows,
        notes=notes,
        data={
            "speeds": speeds,
            "nominal_friction": nominal,
            "frictions": frictions,
            "spin": settings.spin,
            "per_walk": per_walk,
        },
    )
