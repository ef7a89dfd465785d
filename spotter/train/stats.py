"""Per-iteration statistics the curriculum's stage logic reads: assist usage, falls and command tracking by group
(assisted or not), and their exponential averages."""

from __future__ import annotations

import numpy as np

from spotter.assist.curriculum import IterationStats
from spotter.sim.arrays import host, vector_norm
from spotter.sim.env import SpotterEnv


class StatsCollector:
    """Per-iteration statistics for the curriculum: assist usage, falls per group, tracking.

    `add` only keeps each step's arrays (where the environment has them: on the GPU with the Warp backend);
    `result` reads them back once per iteration and reduces them on the host."""

    def __init__(self, env: SpotterEnv):
        self.env = env
        self.records: list[tuple] = []  # per step: (assist force magnitudes (N, 2), assisted, fallen, tracking)
        self.steps = {True: 0, False: 0}
        self.falls = {True: 0, False: 0}
        self.tracking = {True: [], False: []}  # per step, by group

    def add(self, extras: dict, assisted) -> None:
        env = self.env
        mag = vector_norm(env.assist_force, axis=2) / env.robot.weight
        name = env.task.tracking_term
        term = env.last_terms.get(name)
        weight = env.reward_terms[name].weight if name in env.reward_terms else 0.0
        tracking = (term, weight * env.dt) if term is not None and weight else None  # the term and its scale
        self.records.append((mag, env.arrays.copy(assisted), extras["fallen"], tracking))

    def _reduce(self) -> list[np.ndarray]:
        """Reads the recorded steps back to the host: adds them to the per-group step, fall and tracking counts and
        returns the assisted steps' force magnitudes (once per iteration, from `result`)."""
        force_samples = []
        for mag, assisted, fallen, tracking in self.records:
            mag, assisted, fallen = host(mag), host(assisted), host(fallen)
            if assisted.any():
                force_samples.append(mag[assisted])
            for group in (True, False):
                mask = assisted == group
                self.steps[group] += int(mask.sum())
                self.falls[group] += int((fallen & mask).sum())
                if tracking is not None and mask.any():
                    term, scale = tracking
                    self.tracking[group].append(float(host(term)[mask].mean() / scale))
        self.records = []
        return force_samples

    def survival(self, group: bool) -> float | None:
        steps = self.steps[group]
        if steps == 0:
            return None
        episodes = steps * self.env.dt / self.env.task.episode_length_s  # episode-equivalents of time
        return max(0.0, 1.0 - self.falls[group] / episodes)

    def result(self, statistic: str) -> IterationStats:
        force_samples = self._reduce()
        if force_samples:
            mags = np.concatenate(force_samples)
            stat = mags.mean(axis=0) if statistic == "mean" else np.percentile(mags, 90, axis=0)
            assist = (float(stat[0]), float(stat[1]))
        else:
            assist = (0.0, 0.0)
        tracking = self.tracking[True] or self.tracking[False]  # no assisted group (plain PPO): all envs
        return IterationStats(
            assist=assist,
            assisted_survival=self.survival(True) if self.steps[True] else 1.0,
            unassisted_survival=self.survival(False),
            tracking=float(np.mean(tracking)) if tracking else 0.0,
            unassisted_tracking=float(np.mean(self.tracking[False])) if self.tracking[False] else None,
        )


class StatsSmoother:
    """Exponential averages of the survival and tracking statistics (one iteration holds only a few
    episode-lengths of experience, so raw values jump between 0 and 1). The forces stay per iteration: the
    Stage-3 switch uses the last iteration's batch statistic, as the seed does."""

    def __init__(self, alpha: float = 0.1):
        self.alpha = alpha
        self.values: dict[str, float] = {}

    def _ema(self, key: str, value: float | None) -> float | None:
        if value is None:
            return self.values.get(key)
        old = self.values.get(key)
        self.values[key] = value if old is None else old + self.alpha * (value - old)
        return self.values[key]

    def smooth(self, st: IterationStats) -> IterationStats:
        return IterationStats(
            assist=st.assist,
            assisted_survival=self._ema("assisted", st.assisted_survival),
            unassisted_survival=self._ema("unassisted", st.unassisted_survival),
            tracking=self._ema("tracking", st.tracking),
            unassisted_tracking=self._ema("unassisted_tracking", st.unassisted_tracking),
        )
