"""The three-stage assistive force curriculum (METHOD.md section 2), as a small state machine.

Stage 1: assistance available at full cap, a small penalty k_T from the start (the spotter is a last resort,
         not a harness).
Stage 2: entered by a measured criterion (assisted survival and command tracking) or an iteration cap; over
         `ramp_iterations` the penalty rises, the cap on the force itself shrinks, and a growing share of the
         environments is left unassisted (a gradual handover, so unassisted survival becomes measurable).
Stage 3: entered when each force's batch statistic is under `threshold` x m g (the seed: 10 %) and the
         unassisted environments survive and track the command well enough; or forced after
         `stage2_max_iterations`. The
         assistance is removed: forces exactly zero.

`update(stats)` is called once per training iteration with that iteration's statistics; everything the
curriculum knows lives in `state_dict()`, which checkpoints carry, so a resumed run continues its stage.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Literal

from spotter.config.tree import checked


@dataclass
class CurriculumConfig:
    stage1_penalty: float = checked(0.5, ge=0)  # k_T in Stage 1 [reward per (|F1|+|F2|)/(m g) per second]
    penalty_max: float = checked(4.0, ge=0)  # k_T at the end of the Stage-2 ramp
    # share of the largest penalty the cap allows that is paid back to the assisted environments each step, so
    # that a fall never pays (rewards.assist_allowance); 0 = eq. 9 alone (the ablation)
    penalty_allowance: float = checked(1.0, ge=0, le=1)
    stage1_min_iterations: int = checked(30, ge=0)
    stage1_max_iterations: int = checked(250, ge=0)
    entry_survival: float = checked(0.8, ge=0, le=1)  # assisted episodes without a fall, to enter Stage 2
    # command tracking term over its weight (1 = perfect), to enter Stage 2. With the walk's kernel (4 on the linear
    # velocity) standing at the sampled commands pays 0.35 and half the commanded speed 0.63
    entry_tracking: float = checked(0.6, ge=0, le=1)
    ramp_iterations: int = checked(300, gt=0)  # Stage-2 schedule length
    level_floor: float = checked(0.1, ge=0, le=1)  # the cap at the end of the ramp (0.1 x beta x m g per force)
    handover_max: float = checked(0.75, ge=0, le=1)  # unassisted share of environments at the end of the ramp
    threshold: float = checked(
        0.10, gt=0, lt=1
    )  # each force's statistic over m g, to switch to Stage 3 (the seed's 10 %)
    statistic: Literal["mean", "p90"] = "mean"  # over the iteration's assisted steps
    stage3_survival: float = checked(0.6, ge=0, le=1)  # unassisted episodes without a fall, to switch to Stage 3
    # unassisted command tracking (term / weight), also needed for Stage 3: standing survives too (a switch on
    # survival alone handed over robots that had learned to stand)
    stage3_tracking: float = checked(0.55, ge=0, le=1)
    stage2_max_iterations: int = checked(600, ge=0)  # force the switch after this many Stage-2 iterations
    pd_decay_iterations: int = checked(200, gt=0)  # pd mode: the hold decays linearly to zero over this many iterations


@dataclass
class IterationStats:
    """What one training iteration measured (see `trainer.StatsCollector`)."""

    assist: tuple[float, float]  # each force's statistic over m g
    assisted_survival: float  # share of episode-time without falls, assisted environments (1 if none ran)
    unassisted_survival: float | None  # the same for unassisted environments (None if none ran)
    tracking: float  # command tracking term / its weight, mean over the assisted environments' steps
    unassisted_tracking: float | None = None  # the same for the unassisted environments (None if none ran)


@dataclass
class CurriculumState:
    stage: int = 1
    iteration: int = 0  # iterations seen
    stage_start: int = 0  # iteration at which the current stage began
    penalty: float = 0.0  # k_T
    level: float = 1.0  # cap on the force as a share of its bound
    unassisted_share: float = 0.0
    progress: float = 0.0  # how far along the Stage-2 ramp (pd mode: the decay), 0 to 1
    switches: list = field(default_factory=list)  # [{"stage": 2, "iteration": 37, "forced": False}, ...]


class Curriculum:
    def __init__(self, cfg: CurriculumConfig, mode: str = "learned"):
        """`mode`: the run's assist mode (`AssistConfig.mode`): learned, pd or none."""
        self.cfg, self.mode = cfg, mode
        self.s = CurriculumState()
        if mode == "none":
            self.s.stage, self.s.level, self.s.penalty = 3, 0.0, 0.0
        else:
            self.s.penalty = cfg.stage1_penalty if mode == "learned" else 0.0

    @property
    def stage(self) -> int:
        return self.s.stage

    def _switch(self, stage: int, forced: bool) -> None:
        self.s.switches.append({"stage": stage, "iteration": self.s.iteration, "forced": forced})
        self.s.stage, self.s.stage_start = stage, self.s.iteration

    def update(self, stats: IterationStats) -> list[str]:
        """Advance one iteration; return the events (stage switches) for the log."""
        c, s = self.cfg, self.s
        events: list[str] = []
        s.iteration += 1
        if self.mode == "none" or s.stage == 3:
            return events
        in_stage = s.iteration - s.stage_start
        if self.mode == "pd":
            return self._update_pd(stats, events)

        if s.stage == 1:
            ready = stats.assisted_survival >= c.entry_survival and stats.tracking >= c.entry_tracking
            if in_stage >= c.stage1_min_iterations and (ready or in_stage >= c.stage1_max_iterations):
                self._switch(2, forced=not ready)
                events.append(f"stage 2 at iteration {s.iteration}" + ("" if ready else " (iteration cap)"))
            return events

        # stage 2
        progress = self._advance(stats, in_stage, c.ramp_iterations)
        s.penalty = c.stage1_penalty + progress * (c.penalty_max - c.stage1_penalty)
        s.level = 1.0 - progress * (1.0 - c.level_floor)
        s.unassisted_share = progress * c.handover_max
        low = max(stats.assist) < c.threshold
        survives = stats.unassisted_survival is not None and stats.unassisted_survival >= c.stage3_survival
        skilled = stats.unassisted_tracking is not None and stats.unassisted_tracking >= c.stage3_tracking
        ready = low and survives and skilled
        if ready or in_stage >= c.stage2_max_iterations:
            forced = not ready
            self._enter_stage3(forced)
            events.append(f"stage 3 at iteration {s.iteration}" + (" (iteration cap)" if forced else ""))
        return events

    def _advance(self, stats: IterationStats, in_stage: int, length: int) -> float:
        """The ramp's progress after this iteration, by the clock (a schedule paced by the assisted survival was
        measured not to help on kxr's walk)."""
        self.s.progress = min(1.0, in_stage / max(1, length))
        return self.s.progress

    def _update_pd(self, stats: IterationStats, events: list[str]) -> list[str]:
        c, s = self.cfg, self.s
        if s.stage == 1:
            self._switch(2, forced=False)  # the scheduled hold starts decaying at once
            events.append(f"stage 2 at iteration {s.iteration}")
        in_stage = s.iteration - s.stage_start
        s.level = 1.0 - self._advance(stats, in_stage, c.pd_decay_iterations)
        if s.level <= 0.0:
            self._enter_stage3(forced=False)
            events.append(f"stage 3 at iteration {s.iteration}")
        return events

    def _enter_stage3(self, forced: bool) -> None:
        self._switch(3, forced)
        self.s.level, self.s.unassisted_share, self.s.penalty = 0.0, 1.0, 0.0

    def state_dict(self) -> dict:
        return {"config": asdict(self.cfg), "state": asdict(self.s)}

    def load_state_dict(self, data: dict) -> None:
        known = {f.name for f in fields(CurriculumState)}  # older checkpoints carry the deleted timed release's share
        self.s = CurriculumState(**{k: v for k, v in data["state"].items() if k in known})
