"""A file's home pose leaned until its centre of mass stands over its feet.

A keyframe written for a policy that balances (or for a robot hung in the air) may put the centre of mass over
the heels or the toes: held by PD servos alone, such a robot tips over in the stand check although its gains are
fine. The lean keeps the torso's orientation and the feet flat: each leg turns about its hip pitch joint by -d
and its foot back about the ankle pitch joint by +d, which slides the feet under the body. `d` is solved so
that the centre of mass lies over the middle of the soles; a pose whose centre of mass is already within the
middle half of the soles' length is left as the file gives it.
"""

from __future__ import annotations

import mujoco
import numpy as np

from spotter.robots.geometry import aabb_corners, colliding_geoms
from spotter.robots.infer import Parts
from spotter.robots.robot_file import home_qpos

PITCH_AXIS = 0.9  # a joint whose world axis at home has |y| above this is a pitch joint
CENTRED_SHARE = 0.5  # the centre of mass within this share of the soles' half-length of their middle: balanced
MAX_LEAN = 0.35  # [rad] the largest lean tried


def _sole_points(model: mujoco.MjModel, data: mujoco.MjData, bodies: list[int]) -> np.ndarray:
    """World points bounding the colliding geoms of `bodies` (their bounding boxes' corners)."""
    out = [
        data.geom_xpos[g] + aabb_corners(model, g) @ data.geom_xmat[g].reshape(3, 3).T
        for g in colliding_geoms(model, bodies)
    ]
    return np.concatenate(out) if out else np.zeros((0, 3))


def _offset(model: mujoco.MjModel, data: mujoco.MjData, root: int, feet: list[int]) -> tuple[float, float]:
    """The centre of mass's x ahead of the soles' middle, and the soles' half-length [m] (0, 0: feet without
    collision geometry, whose soles a config gives later)."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    pts = _sole_points(model, data, feet)
    if not len(pts):
        return 0.0, 0.0
    lo, hi = float(pts[:, 0].min()), float(pts[:, 0].max())
    return float(data.subtree_com[root][0]) - (lo + hi) / 2, (hi - lo) / 2


def _leg_pitch_joints(model: mujoco.MjModel, data: mujoco.MjData, parts: Parts) -> list[tuple[int, int, float, float]]:
    """Per leg: (hip pitch joint, ankle pitch joint, the sign of each one's axis along world y)."""
    mujoco.mj_kinematics(model, data)
    out = []
    for foot in parts.feet or ():
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, foot)
        chain = []
        while b > 0:
            for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
                name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
                if name in parts.leg_joints and abs(data.xaxis[j][1]) > PITCH_AXIS:
                    chain.append(j)
            b = int(model.body_parentid[b])
        if len(chain) >= 2:  # foot first: the last is the hip's
            ankle, hip = chain[0], chain[-1]
            out.append((hip, ankle, float(np.sign(data.xaxis[hip][1])), float(np.sign(data.xaxis[ankle][1]))))
    return out


def balance_home(
    model: mujoco.MjModel, root: int, parts: Parts, home: dict[str, float], notes: list[str], source: list[str]
) -> None:
    """Lean `home` (joint -> angle, edited in place) until the centre of mass is over the soles' middle; what was
    done is added to `source` (the home pose's provenance)."""
    if parts.feet is None:
        return
    data = mujoco.MjData(model)
    base = home_qpos(model, home)
    data.qpos[:] = base
    feet = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f) for f in parts.feet]
    offset, half = _offset(model, data, root, feet)
    legs = _leg_pitch_joints(model, data, parts)
    if half <= 0 or abs(offset) <= CENTRED_SHARE * half or len(legs) != 2:
        return

    def leaned(lean: float) -> np.ndarray:
        q = base.copy()
        for hip, ankle, s_hip, s_ankle in legs:
            q[model.jnt_qposadr[hip]] -= s_hip * lean
            q[model.jnt_qposadr[ankle]] += s_ankle * lean
        return q

    def error(lean: float) -> float:
        data.qpos[:] = leaned(lean)
        return _offset(model, data, root, feet)[0]

    a, b = 0.0, 0.05
    fa, fb = offset, error(b)
    for _ in range(20):  # secant steps on a smooth, nearly linear function
        if abs(fb - fa) < 1e-12:
            break
        a, b, fa = b, float(np.clip(b - fb * (b - a) / (fb - fa), -MAX_LEAN, MAX_LEAN)), fb
        fb = error(b)
        if abs(fb) < 1e-4:
            break
    q = leaned(b)
    for hip, ankle, _, _ in legs:
        for j in (hip, ankle):
            lo, hi = model.jnt_range[j] if model.jnt_limited[j] else (-np.inf, np.inf)
            if not lo <= q[model.jnt_qposadr[j]] <= hi:
                notes.append("the home pose's centre of mass is off its feet, and leaning it hits a joint limit")
                return
    for hip, ankle, _, _ in legs:
        for j in (hip, ankle):
            home[mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)] = float(q[model.jnt_qposadr[j]])
    source.append(f"leaned {np.degrees(b):.1f} deg at the hips and ankles over the feet")
    notes.append(
        f"home pose leaned by {np.degrees(b):.1f} deg at the hips and ankles: its centre of mass was {offset * 100:.1f}"
        f" cm {'ahead of' if offset > 0 else 'behind'} the soles' middle ({half * 200:.1f} cm long)"
    )
