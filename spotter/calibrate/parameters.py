"""The calibratable physical parameters, their default search ranges, and the parameter file.

Values mean what `spotter.robustness.physical_fields` makes of them (friction: the robot geoms' sliding
friction; *_scale: multipliers of the model as built; frictionloss: a share of each joint's torque limit;
latency_steps: control steps between a joint target and the servo). The parameter file is what
`spotter train --params` and domain randomisation read as nominal values."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from spotter.errors import SpotterError
from spotter.files import atomic_write_text


@dataclass(frozen=True)
class Parameter:
    name: str
    low: float
    high: float
    integer: bool = False
    unit: str = ""

    def clip(self, value: float) -> float:
        v = float(np.clip(value, self.low, self.high))
        return float(round(v)) if self.integer else v


PARAMETERS = {
    p.name: p
    for p in (
        Parameter("friction", 0.3, 1.6, unit="coefficient"),
        Parameter("damping_scale", 0.5, 2.0, unit="x"),
        Parameter("frictionloss", 0.0, 0.05, unit="x torque limit"),
        Parameter("armature_scale", 0.5, 2.0, unit="x"),
        Parameter("kp_scale", 0.7, 1.3, unit="x"),
        Parameter("mass_scale", 0.8, 1.2, unit="x"),
        Parameter("strength_scale", 0.6, 1.2, unit="x"),
        Parameter("latency_steps", 0, 3, integer=True, unit="control steps"),
    )
}
# mass is left out by default: a robot can be weighed, and a walking log fixes only the ratio mass / kp (a servo's
# sag under load, measured on jaxon: docs/results.md, calibration)
DEFAULT_PARAMS = ("kp_scale", "frictionloss", "armature_scale", "damping_scale", "latency_steps")


def parse_params(text: str) -> list[Parameter]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in PARAMETERS]
    if unknown or not names:
        raise SpotterError(
            f"unknown parameter {unknown[0] if unknown else text!r}; parameters: {', '.join(PARAMETERS)}"
        )
    if len(set(names)) != len(names):
        raise SpotterError(f"a parameter is named twice in {text!r}")
    return [PARAMETERS[n] for n in names]


def parse_range(text: str, params: list[Parameter]) -> list[Parameter]:
    """`NAME=LOW:HIGH` replaces one parameter's range."""
    name, sep, rest = text.partition("=")
    lo_text, sep2, hi_text = rest.partition(":")
    by_name = {p.name: p for p in params}
    if not sep or not sep2 or name not in by_name:
        raise SpotterError(f"--range NAME=LOW:HIGH for a calibrated parameter ({', '.join(by_name)}); got {text!r}")
    try:
        lo, hi = float(lo_text), float(hi_text)
    except ValueError:
        raise SpotterError(f"--range {text!r}: LOW and HIGH must be numbers") from None
    if not lo < hi or (name != "latency_steps" and lo < 0):
        raise SpotterError(f"--range {text!r}: need 0 <= LOW < HIGH")
    return [Parameter(p.name, lo, hi, p.integer, p.unit) if p.name == name else p for p in params]


def to_unit(params: list[Parameter], values: dict[str, float]) -> np.ndarray:
    return np.array([(values[p.name] - p.low) / (p.high - p.low) for p in params])


def from_unit(params: list[Parameter], x: np.ndarray) -> dict[str, float]:
    """A point of the unit cube to parameter values (clipped into range, integers rounded)."""
    return {p.name: p.clip(p.low + float(xi) * (p.high - p.low)) for p, xi in zip(params, x)}


def write_param_file(path: str, robot: str, params: dict[str, float], extra: dict) -> None:
    """{"robot": ..., "params": {...}, ...}: `load_nominal` reads "params"."""
    atomic_write_text(path, json.dumps({"robot": robot, "params": params, **extra}, indent=2) + "\n")
