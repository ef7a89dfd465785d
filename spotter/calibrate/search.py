"""Search the parameter box: random, grid or CMA-ES (pycma), each candidate one simulation, in parallel."""

from __future__ import annotations

import itertools
import math
import multiprocessing
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from spotter.calibrate.parameters import Parameter, from_unit, to_unit
from spotter.calibrate.rollout import Problem, evaluate
from spotter.sim.physics import available_cores

METHODS = ("random", "grid", "cma")
_PROBLEM: Problem | None = None  # the worker processes' copy (inherited through fork)


def _evaluate_in_worker(params: dict[str, float]) -> float:
    assert _PROBLEM is not None
    return evaluate(_PROBLEM, params)


@dataclass
class History:
    params: list[dict[str, float]] = field(default_factory=list)
    losses: list[float] = field(default_factory=list)

    def best(self) -> tuple[dict[str, float], float]:
        i = int(np.argmin(self.losses))
        return self.params[i], self.losses[i]


class Evaluator:
    """Evaluates batches of candidates on `workers` processes (1: in this process); logs progress."""

    def __init__(self, problem: Problem, workers: int, budget: int, progress: bool = True):
        global _PROBLEM
        self.problem, self.budget, self.progress = problem, budget, progress
        self.phase = "eval"
        self.workers = max(1, workers)
        self.history = History()
        self.start = time.perf_counter()
        self.pool = None
        if self.workers > 1:
            _PROBLEM = problem
            self.pool = multiprocessing.get_context("fork").Pool(self.workers)

    def __enter__(self) -> "Evaluator":
        return self

    def __exit__(self, *exc) -> None:
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()

    def __call__(self, candidates: list[dict[str, float]]) -> list[float]:
        if self.pool is None:
            losses = [evaluate(self.problem, c) for c in candidates]
        else:
            losses = self.pool.map(_evaluate_in_worker, candidates, chunksize=1)
        self.history.params.extend(candidates)
        self.history.losses.extend(losses)
        if self.progress:
            self._report()
        return losses

    def _report(self) -> None:
        n, elapsed = len(self.history.losses), time.perf_counter() - self.start
        rate = n / max(elapsed, 1e-9)
        eta = max(self.budget - n, 0) / max(rate, 1e-9)
        _, best = self.history.best()
        print(
            f"{self.phase} {n:5d}/{self.budget} | best loss {best:.4g} | {rate:.2f} evals/s | "
            f"{time.strftime('%H:%M:%S', time.gmtime(elapsed))} | ETA {time.strftime('%H:%M:%S', time.gmtime(eta))}",
            file=sys.stderr,
            flush=True,
        )


def default_workers() -> int:
    return available_cores()


def grid_points(params: list[Parameter], budget: int) -> list[np.ndarray]:
    """A full factorial grid of at most `budget` points: every axis starts with its two ends, then the axis with
    the fewest points that can gain one without the product exceeding the budget does (an integer axis holds at
    most its own values)."""
    limit = [int(p.high - p.low) + 1 if p.integer else budget for p in params]
    counts = [min(2, n) for n in limit]
    while True:
        fits = [
            i
            for i in range(len(params))
            if counts[i] < limit[i] and math.prod(counts) // counts[i] * (counts[i] + 1) <= budget
        ]
        if not fits:
            break
        counts[min(fits, key=lambda k: counts[k])] += 1
    axes = []
    for p, n in zip(params, counts):
        values = np.linspace(0.0, 1.0, n)
        if p.integer:
            values = np.unique(np.rint(p.low + values * (p.high - p.low)) - p.low) / (p.high - p.low)
        axes.append(values)
    return [np.array(x) for x in itertools.product(*axes)][:budget]


def run_search(
    method: str,
    params: list[Parameter],
    start: dict[str, float],
    evaluator: Evaluator,
    budget: int,
    seed: int,
) -> None:
    """Spend `budget` evaluations (the start point included) with `method`; results land in evaluator.history."""
    x0 = np.clip(to_unit(params, start), 0.0, 1.0)
    (x0_loss,) = evaluator([from_unit(params, x0)])
    left = budget - 1
    if method == "random":
        rng = np.random.default_rng(seed)
        evaluator([from_unit(params, x) for x in rng.uniform(0.0, 1.0, (left, len(params)))])
    elif method == "grid":
        evaluator([from_unit(params, x) for x in grid_points(params, left)])
    elif method == "cma":
        import cma

        # integer parameters first, one at a time over their values (the others at the start): CMA-ES on a
        # rounded coordinate sits on plateaus (measured: 150 of 600 evaluations at the wrong latency on jaxon)
        for i, p in enumerate(params):
            if not p.integer or left <= 0:
                continue
            candidates = [x0.copy() for _ in range(int(p.high - p.low) + 1)]
            for k, x in enumerate(candidates):
                x[i] = k / (p.high - p.low)
            candidates = [x for x in candidates if from_unit(params, x) != from_unit(params, x0)][:left]
            losses = evaluator([from_unit(params, x) for x in candidates])
            left -= len(candidates)
            best = int(np.argmin(losses)) if losses else 0
            if losses and losses[best] < x0_loss:
                x0, x0_loss = candidates[best], losses[best]
        popsize = max(4 + int(3 * math.log(len(params))), evaluator.workers)
        es = cma.CMAEvolutionStrategy(
            x0.tolist(), 0.3, {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed + 1, "verbose": -9}
        )
        while left > 0:
            xs = es.ask()[:left]
            losses = evaluator([from_unit(params, np.asarray(x)) for x in xs])
            left -= len(xs)
            if len(xs) == popsize:
                es.tell(xs, losses)
    else:
        raise ValueError(f"unknown method {method!r}")


def sensitivity(
    params: list[Parameter], best: dict[str, float], best_loss: float, evaluator: Evaluator, share: float = 0.1
) -> dict[str, float]:
    """Relative loss increase when each parameter moves `share` of its range off the best (the smaller of the two
    sides that stay in range): near zero means the log cannot tell that parameter's values apart; negative, that
    a neighbour scored lower (a rugged loss or an unconverged search)."""
    candidates, owners = [], []
    for p in params:
        step = max(share * (p.high - p.low), 1.0 if p.integer else 0.0)
        for sign in (-1.0, 1.0):
            value = p.clip(best[p.name] + sign * step)
            if value != best[p.name]:
                candidates.append({**best, p.name: value})
                owners.append(p.name)
    evaluator.phase, evaluator.budget = "sensitivity probe", len(evaluator.history.losses) + len(candidates)
    losses = evaluator(candidates) if candidates else []
    rise: dict[str, list[float]] = {p.name: [] for p in params}
    for name, value in zip(owners, losses):
        rise[name].append(value / max(best_loss, 1e-12) - 1.0)
    return {name: float(min(v)) if v else 0.0 for name, v in rise.items()}


def calibrate(problem, params, nominal, method, budget, seed, workers, progress) -> dict:
    """The search from the nominal values within `budget` simulations, then the sensitivity probes around the best."""
    import time

    start = time.perf_counter()
    with Evaluator(problem, workers or default_workers(), budget, progress) as evaluator:
        run_search(method, params, nominal, evaluator, budget, seed)
        searched = len(evaluator.history.losses)
        best, best_loss = evaluator.history.best()
        wall = time.perf_counter() - start
        probes = sensitivity(params, best, best_loss, evaluator)
    return {
        "best_params": best,
        "best_loss": best_loss,
        "nominal_loss": evaluator.history.losses[0],
        "evaluations": searched,
        "wall_s": wall,
        "sensitivity": probes,
        "history": evaluator.history,
    }
