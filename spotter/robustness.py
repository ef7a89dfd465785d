"""Sim-to-real pieces (the seed's section 2), each separate, composable and off by default:

- `ObservationNoise`: additive Gaussian noise on the `policy` group only (the critic sees the clean state):
  joint positions N(0, 3 deg), roll/pitch N(0, 3 deg), angular velocity N(0, 5 deg/s); `level` scales all.
- `InitialNoise`: N(0, 4 deg) on every actuated joint at reset.
- `Pushes`: random-direction forces of 15 % of the weight on the centre of gravity, the left hand and the
  right hand, on average 1.0 s apart (exponential gaps), each lasting `duration_s`.
- `DomainRandomization`: per episode and environment, ground/foot friction, link mass scale and centre-of-mass
  offsets, joint damping, friction loss and armature, PD gain and motor strength scales, action latency.
  Ranges are centred on nominal values a parameter file (JSON, written by calibration) can set.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from spotter.errors import SpotterError
from spotter.files import read_json
from spotter.sim.policy_io import OBS_BLOCK_NAMED

if TYPE_CHECKING:
    from spotter.sim.env import SpotterEnv

DEG = np.pi / 180.0


@dataclass
class NoiseConfig:
    enabled: bool = False
    level: float = 1.0  # global multiplier
    joint_pos_std: float = 3.0 * DEG  # [rad]
    euler_std: float = 3.0 * DEG  # [rad]
    gyro_std: float = 5.0 * DEG  # [rad/s]
    initial_joint_std: float = 4.0 * DEG  # [rad] at reset
    initial_only: bool = False  # only the initial-state noise (evaluations: episodes differ, observations clean)


@dataclass
class PushConfig:
    enabled: bool = False
    weight_fraction: float = 0.15  # force magnitude over m g
    mean_interval_s: float = 1.0  # mean gap between pushes (exponential)
    duration_s: float = 0.1  # how long each push lasts
    targets: tuple[str, ...] = ("com", "left_hand", "right_hand")


@dataclass
class RandomizationConfig:
    enabled: bool = False
    # foot/ground friction coefficient: slippery to rubber soles (None: the robot's own, not randomised)
    friction: tuple[float, float] | None = (0.3, 1.6)
    mass_scale: tuple[float, float] = (0.9, 1.1)  # every link
    com_offset: float = 0.02  # [share of the leg length] CoM shift of the torso, each axis
    damping_scale: tuple[float, float] = (0.5, 1.5)
    # [share of each joint's torque limit]. Off by default: any friction loss adds a constraint row per joint,
    # which cost 15 % of kxr's throughput (spotter bench --robust, 2026-12-14); set a range or a calibrated value
    frictionloss: tuple[float, float] = (0.0, 0.0)
    armature_scale: tuple[float, float] = (0.8, 1.2)
    kp_scale: tuple[float, float] = (0.85, 1.15)
    strength_scale: tuple[float, float] = (0.85, 1.0)  # motor torque limit
    latency_steps: tuple[int, int] = (0, 1)  # control steps of action delay, inclusive
    nominal_file: str | None = None  # JSON of nominal values (see `load_nominal`)

    @staticmethod
    def fixed(nominal_file: str) -> "RandomizationConfig":
        """No randomisation: every environment simulates the parameter file's values (the others as built)."""
        nominal = load_nominal(nominal_file)

        def at(key: str) -> tuple[float, float]:
            v = float(nominal.get(key, IDENTITY[key]))
            return v, v

        friction = at("friction") if "friction" in nominal else None
        ranges = {k: at(k) for k in IDENTITY if k not in ("latency_steps",)}
        latency = int(round(float(nominal.get("latency_steps", 0))))
        return RandomizationConfig(
            enabled=True,
            friction=friction,
            com_offset=0.0,
            latency_steps=(latency, latency),
            nominal_file=nominal_file,
            **ranges,
        )


@dataclass
class RobustnessConfig:
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    pushes: PushConfig = field(default_factory=PushConfig)
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)

    @staticmethod
    def seed_defaults() -> "RobustnessConfig":
        """Everything on, with the seed's figures."""
        return RobustnessConfig(NoiseConfig(enabled=True), PushConfig(enabled=True), RandomizationConfig(enabled=True))

    @staticmethod
    def from_dict(d: dict | None) -> "RobustnessConfig":
        if not d:
            return RobustnessConfig()
        r = d.get("randomization", {})
        r = {k: tuple(v) if isinstance(v, list) else v for k, v in r.items()}
        p = dict(d.get("pushes", {}))
        if "targets" in p:
            p["targets"] = tuple(p["targets"])
        return RobustnessConfig(NoiseConfig(**d.get("noise", {})), PushConfig(**p), RandomizationConfig(**r))


class ObservationNoise:
    def __init__(self, cfg: NoiseConfig, env: "SpotterEnv"):
        self.cfg, self.rng = cfg, env.rng
        layout = env.observation_layout()
        std = []
        for name, size, obs_scale in layout:  # each block's sensor noise, as `OBS_BLOCKS` names it
            noise_field = OBS_BLOCK_NAMED[name].noise
            std.extend([(getattr(cfg, noise_field) if noise_field else 0.0) * obs_scale] * size)
        self.std = env.arrays.constant(cfg.level * np.asarray(std))

    def apply(self, policy_obs: np.ndarray) -> np.ndarray:
        return policy_obs + self.rng.standard_normal(policy_obs.shape) * self.std


class Pushes:
    """Timers and active pushes per environment; adds its forces to xfrc_applied every control step."""

    def __init__(self, cfg: PushConfig, env: "SpotterEnv"):
        self.cfg, self.rng, self.dt = cfg, env.rng, env.dt
        self.arrays = a = env.arrays
        n = env.num_envs
        r = env.robot
        bodies = {"com": r.pelvis_body, "left_hand": r.hand_bodies[0], "right_hand": r.hand_bodies[1]}
        try:
            self.target_bodies = a.constant(np.array([bodies[t] for t in cfg.targets]))
        except KeyError as err:
            raise SpotterError(f"unknown push target {err.args[0]!r}; targets: {', '.join(bodies)}") from None
        self.magnitude = cfg.weight_fraction * r.weight  # [N]
        self.next_push = self.rng.exponential(cfg.mean_interval_s, n)  # [s] from now
        self.remaining = a.zeros(n)  # [s] of the active push
        self.target = a.ints(n)  # index into target_bodies
        self.force = a.zeros((n, 3))
        self.count = a.ints(n)
        self.gaps: list[float] = []  # [s] between consecutive push starts, for tests and logs
        self._since_last = a.zeros(n)
        self.com_index = cfg.targets.index("com") if "com" in cfg.targets else -1

    def reset(self, ids: np.ndarray) -> None:
        self.next_push[ids] = self.rng.exponential(self.cfg.mean_interval_s, len(ids))
        self.remaining[ids] = 0.0
        self._since_last[ids] = 0.0

    def step(self, env: "SpotterEnv") -> None:
        xp = self.arrays.xp
        self.next_push -= self.dt
        self._since_last += self.dt
        self.remaining = xp.clip(self.remaining - self.dt, 0.0, None)
        start = self.arrays.nonzero(self.next_push <= 0.0)
        if start.shape[0]:
            k = int(start.shape[0])
            d = self.rng.standard_normal((k, 3))
            self.force[start] = self.magnitude * d / xp.linalg.vector_norm(d, axis=1, keepdims=True)
            self.target[start] = self.rng.integers(0, self.target_bodies.shape[0], k)
            self.remaining[start] = self.cfg.duration_s
            self.next_push[start] += self.rng.exponential(self.cfg.mean_interval_s, k)
            self.count[start] += 1
            again = start[self.count[start] > 1]
            self.gaps.extend(self._since_last[again].tolist())
            self._since_last[start] = 0.0
        active = self.arrays.nonzero(self.remaining > 0.0)
        if active.shape[0]:
            bodies = self.target_bodies[self.target[active]]
            xfrc = env.sim.xfrc_applied
            xfrc[active, bodies, :3] += self.force[active]
            # the CoG push acts at the robot's centre of mass: add the moment about the root body's CoM
            com = self.target[active] == self.com_index
            ids = active[com]
            if ids.shape[0]:
                arm = env.state.com_pos[ids] - env.sim.xipos[ids, env.robot.pelvis_body]
                xfrc[ids, env.robot.pelvis_body, 3:] += xp.linalg.cross(arm, self.force[ids])


def load_nominal(path: str | None) -> dict:
    """Nominal values from a parameter file: {"friction": 0.8, "damping_scale": 1.2, "kp_scale": 0.95,
    "mass_scale": 1.0, "armature_scale": 1.0, "strength_scale": 1.0, "latency_steps": 1, "frictionloss": 0.0}."""
    if not path:
        return {}
    data = read_json(path, "parameter file")
    if not isinstance(data, dict):
        raise SpotterError(f"parameter file {path} must be a JSON object")
    return data.get("params", data)


# the physical parameters a parameter file, domain randomisation and calibration share; their identity values
# (the model as built; friction: the robot's own foot friction)
PHYSICAL = ("friction", "mass_scale", "damping_scale", "armature_scale", "kp_scale", "strength_scale", "frictionloss")
IDENTITY = {
    "mass_scale": 1.0,
    "damping_scale": 1.0,
    "armature_scale": 1.0,
    "kp_scale": 1.0,
    "strength_scale": 1.0,
    "frictionloss": 0.0,
    "latency_steps": 0,
}
FIELDS = (
    "geom_friction",
    "body_mass",
    "body_inertia",
    "dof_damping",
    "dof_frictionloss",
    "dof_armature",
    "actuator_gainprm",
    "actuator_biasprm",
    "actuator_forcerange",
)


def model_base(model) -> dict[str, np.ndarray]:
    """Copies of the model fields the physical parameters scale, as built."""
    return {name: getattr(model, name).copy() for name in FIELDS}


def physical_fields(base: dict[str, np.ndarray], robot, values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Model fields for n parameter sets (`values[k]` of shape (n,), every key of PHYSICAL): (n, ...) arrays.
    friction: the robot geoms' sliding friction; *_scale: multipliers (mass scales inertia too; kp scales the
    position servo's gain and its bias alike); frictionloss: a share of each actuated joint's torque limit."""
    n = len(values["friction"])

    def tiled(name: str) -> np.ndarray:
        return np.repeat(base[name][None], n, axis=0)

    model = robot.model
    out = {}
    friction = tiled("geom_friction")
    robot_geoms = np.flatnonzero(model.geom_bodyid != 0)
    friction[:, robot_geoms, 0] = values["friction"][:, None]
    out["geom_friction"] = friction
    out["body_mass"] = base["body_mass"] * values["mass_scale"][:, None]
    out["body_inertia"] = base["body_inertia"] * values["mass_scale"][:, None, None]
    out["dof_damping"] = base["dof_damping"] * values["damping_scale"][:, None]
    out["dof_armature"] = base["dof_armature"] * values["armature_scale"][:, None]
    loss = tiled("dof_frictionloss")
    loss[:, robot.dof_adr] = values["frictionloss"][:, None] * robot.torque_limit
    out["dof_frictionloss"] = loss
    kp = base["actuator_gainprm"][:, 0] * values["kp_scale"][:, None]
    gain, bias = tiled("actuator_gainprm"), tiled("actuator_biasprm")
    gain[:, :, 0] = kp
    bias[:, :, 1] = -kp
    out["actuator_gainprm"], out["actuator_biasprm"] = gain, bias
    out["actuator_forcerange"] = base["actuator_forcerange"] * values["strength_scale"][:, None, None]
    return out


def load_physical_params(path: str) -> dict[str, float]:
    """The physical parameters of a parameter file (`spotter calibrate` writes them), checked: one-line errors."""
    params = load_nominal(path)
    known = (*PHYSICAL, "latency_steps")
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise SpotterError(f"{path}: unknown parameter {unknown[0]!r}; parameters: {', '.join(known)}")
    bad = [k for k, v in params.items() if not isinstance(v, (int, float)) or v < 0]
    if bad:
        raise SpotterError(f"{path}: parameter {bad[0]!r} must be a number >= 0")
    return {k: float(v) for k, v in params.items()}


def identity_params(robot) -> dict[str, float]:
    return {"friction": float(robot.config.foot_friction), **IDENTITY}


def with_params(robot, params: dict[str, float]):
    """A copy of `robot.model` with physical parameters set (unnamed ones as built); derived constants updated."""
    import copy

    import mujoco

    values = {**identity_params(robot), **params}
    model = copy.deepcopy(robot.model)
    fields = physical_fields(model_base(robot.model), robot, {k: np.array([float(values[k])]) for k in PHYSICAL})
    for name, arr in fields.items():
        getattr(model, name)[:] = arr[0]
    mujoco.mj_setConst(model, mujoco.MjData(model))
    return model


class DomainRandomization:
    """Per-environment model parameters through `mujoco.batch`'s expanded fields, redrawn at each reset."""

    def __init__(self, cfg: RandomizationConfig, env: "SpotterEnv"):
        self.cfg, self.rng, self.env = cfg, env.rng, env
        model, b = env.robot.model, env.sim.batch
        nominal = load_nominal(cfg.nominal_file)
        # each range is centred on the parameter file's nominal value, else on its own middle
        self.ranges = {k: getattr(cfg, k) for k in PHYSICAL}
        if self.ranges["friction"] is None:  # the robot's own friction, held
            own = float(env.robot.config.foot_friction)
            self.ranges["friction"] = (own, own)
        self.center = {
            k: float(nominal.get(k, 0.5 * sum(self.ranges.get(k, cfg.latency_steps))))
            for k in (*PHYSICAL, "latency_steps")
        }
        self.base = model_base(model)
        self.base_ipos = model.body_ipos.copy()
        self.fields = {name: b.expand(name) for name in (*FIELDS, "body_ipos")}
        n = env.num_envs
        self.values = {k: np.ones(n) for k in PHYSICAL}
        self.latency = np.zeros(n, dtype=np.int64)

    def _draw(self, key: str, lo_hi: tuple[float, float], n: int) -> np.ndarray:
        lo, hi = lo_hi
        half = 0.5 * (hi - lo)
        return np.clip(self.center[key] + self.rng.uniform(-half, half, n), 0.0, None)

    def reset(self, ids: np.ndarray) -> None:
        c, n, f = self.cfg, len(ids), self.fields
        v = {k: self._draw(k, self.ranges[k], n) for k in PHYSICAL}
        for k, arr in v.items():
            self.values[k][ids] = arr
        for name, arr in physical_fields(self.base, self.env.robot, v).items():
            f[name][ids] = arr
        leg = self.env.robot.base_height
        ipos = np.repeat(self.base_ipos[None], n, axis=0)
        ipos[:, self.env.robot.torso_body] += self.rng.uniform(-1, 1, (n, 3)) * c.com_offset * leg
        f["body_ipos"][ids] = ipos
        lo, hi = c.latency_steps
        center = self.center["latency_steps"]
        self.latency[ids] = np.clip(
            np.rint(center + self.rng.uniform(-0.5 * (hi - lo), 0.5 * (hi - lo), n)).astype(np.int64), lo, hi
        )
        # masses, inertias and armature feed derived quantities (subtree masses, dof_invweight0, ...)
        self.env.sim.batch.set_const(ids)


class ActionLatency:
    """Delays joint targets by each environment's latency (in control steps)."""

    def __init__(self, env: "SpotterEnv", max_steps: int):
        self.buffer = np.repeat(env.target[None], max_steps + 1, axis=0)  # (K+1, N, nu), newest first

    def reset(self, ids: np.ndarray, home: np.ndarray) -> None:
        self.buffer[:, ids] = home

    def apply(self, target: np.ndarray, latency: np.ndarray) -> np.ndarray:
        self.buffer = np.roll(self.buffer, 1, axis=0)
        self.buffer[0] = target
        return self.buffer[latency, np.arange(target.shape[0])]


class Robustness:
    """The enabled pieces for one environment, called from `SpotterEnv` at reset, step and observation."""

    def __init__(self, cfg: RobustnessConfig, env: "SpotterEnv"):
        self.cfg = cfg
        self.noise = ObservationNoise(cfg.noise, env) if cfg.noise.enabled and not cfg.noise.initial_only else None
        self.initial_std = cfg.noise.level * cfg.noise.initial_joint_std if cfg.noise.enabled else 0.0
        self.pushes = Pushes(cfg.pushes, env) if cfg.pushes.enabled else None
        self.dr = DomainRandomization(cfg.randomization, env) if cfg.randomization.enabled else None
        self.latency = ActionLatency(env, cfg.randomization.latency_steps[1]) if self.dr is not None else None
        self.rng = env.rng

    def reset(self, env: "SpotterEnv", ids: np.ndarray) -> None:
        """After the home-pose reset of `ids`, before their forward pass."""
        if self.dr is not None:
            self.dr.reset(ids)
            self.latency.reset(ids, env.home)
        if self.initial_std > 0.0:
            q = env.sim.qpos
            noise = self.rng.standard_normal((ids.shape[0], env.robot.nu)) * self.initial_std
            joint = env.arrays.xp.clip(env.home + noise, env.lo, env.hi)
            q[ids[:, None], env.reader.qpos_adr[None, :]] = joint
        if self.pushes is not None:
            self.pushes.reset(ids)

    def delay(self, target: np.ndarray) -> np.ndarray:
        return target if self.latency is None else self.latency.apply(target, self.dr.latency)


def summarize(cfg: RobustnessConfig) -> str:
    r = cfg.randomization
    fixed = (
        r.enabled
        and r.com_offset == 0
        and all(v is None or v[0] == v[1] for v in (r.friction, *(getattr(r, k) for k in IDENTITY)))
    )
    on = [
        name
        for name, part in (("noise", cfg.noise), ("pushes", cfg.pushes), ("randomization", cfg.randomization))
        if part.enabled and not (name == "randomization" and fixed)
    ]
    if fixed:
        on.append(f"parameters from {r.nominal_file}")
    return ", ".join(on) if on else "off"
