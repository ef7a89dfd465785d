"""The robot's left-right mirror: what its observations and actions become when the world is reflected through the
robot's sagittal plane (the x-z plane of its root at home), for PPO's symmetry augmentation (`ppo.symmetry`;
Mittal et al., "Symmetry Considerations for Learning Task Symmetric Robot Policies", ICRA 2024).

A reflection maps every vector (velocity, force) (x, y, z) -> (x, -y, z) and every axial vector (angular velocity,
rotation axis) to (-x, y, -z); left and right swap. Each observation or action block is then a signed permutation
of itself. The joints' partners and signs come from the model's geometry, not from names: joint j's partner is the
joint whose anchor is j's anchor reflected and whose axis is j's axis reflected, the sign their axes' agreement. So
an imported robot gets its mirror as the built-in ones do, or a one-line error saying which joint has no partner.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from spotter.robots.robot import Robot, home_data, root_id
from spotter.sim.arrays import host
from spotter.sim.critic import critic_blocks
from spotter.sim.policy_io import OBS_BLOCK_NAMED

if TYPE_CHECKING:
    from spotter.sim.env import SpotterEnv

VECTOR = np.array([1.0, -1.0, 1.0])  # a reflected velocity or force
AXIAL = np.array([-1.0, 1.0, -1.0])  # a reflected angular velocity or rotation axis
MATCH_TOLERANCE_M = 1e-3  # how far a joint's reflected anchor may lie from its partner's


@dataclass(frozen=True)
class SignedPermutation:
    """out[:, k] = sign[k] * x[:, index[k]]; a mirror applied twice is the identity."""

    index: np.ndarray  # (n,) int
    sign: np.ndarray  # (n,) +1 or -1

    def __call__(self, x: Any) -> Any:
        return x[:, self.index] * self.sign

    @staticmethod
    def identity(n: int) -> SignedPermutation:
        return SignedPermutation(np.arange(n), np.ones(n))

    @staticmethod
    def signs(*signs: float) -> SignedPermutation:
        """A block whose entries stay in place, some negated."""
        return SignedPermutation(np.arange(len(signs)), np.asarray(signs, dtype=float))

    @staticmethod
    def swap_pairs(per_side: np.ndarray) -> SignedPermutation:
        """Two sides of `len(per_side)` entries each (left first) swapped, each entry times `per_side`'s sign."""
        k = len(per_side)
        return SignedPermutation(np.r_[np.arange(k, 2 * k), np.arange(k)], np.r_[per_side, per_side].astype(float))

    @staticmethod
    def concat(parts: list[SignedPermutation]) -> SignedPermutation:
        index, sign, offset = [], [], 0
        for p in parts:
            index.append(p.index + offset)
            sign.append(p.sign)
            offset += len(p.index)
        return SignedPermutation(np.concatenate(index).astype(int), np.concatenate(sign).astype(float))

    def subset(self, members: np.ndarray) -> SignedPermutation:
        """The mirror restricted to `members` (indices into the full vector), which it must map onto themselves."""
        position = {int(m): k for k, m in enumerate(members)}
        partners = [int(self.index[m]) for m in members]
        missing = [p for p in partners if p not in position]
        if missing:
            raise ValueError(f"the driven joints are not closed under the mirror (index {missing[0]} is left out)")
        return SignedPermutation(np.array([position[p] for p in partners]), self.sign[members].astype(float))


def joint_mirror(robot: Robot) -> SignedPermutation:
    """Over the robot's actuated joints (actuator order): each joint's partner and the sign of its angle."""
    m = robot.model
    d = home_data(m)
    root = root_id(m)
    frame = d.xmat[root].reshape(3, 3)  # root axes in world coordinates (columns)
    joints = [int(m.actuator_trnid[i, 0]) for i in range(m.nu)]
    anchor = (np.array([d.xanchor[j] for j in joints]) - d.xpos[root]) @ frame
    axis = np.array([d.xaxis[j] for j in joints]) @ frame
    # joints between a joint and the root: partners lie as deep in their chains (a wrist's two pitch joints can
    # share an anchor and an axis at home)
    depth = np.array([_joints_above(m, j) for j in joints])
    index, sign = np.zeros(m.nu, dtype=int), np.zeros(m.nu)
    for i in range(m.nu):
        distance = np.linalg.norm(anchor - anchor[i] * VECTOR, axis=1)
        agreement = axis @ (axis[i] * AXIAL)
        candidates = np.flatnonzero((distance < MATCH_TOLERANCE_M) & (np.abs(agreement) > 0.99) & (depth == depth[i]))
        if len(candidates) != 1:
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, joints[i])
            raise ValueError(f"robot {robot.name!r} is not left-right symmetric: joint {name!r} has no mirror partner")
        index[i], sign[i] = candidates[0], np.sign(agreement[candidates[0]])
    return SignedPermutation(index, sign)


def _joints_above(m: mujoco.MjModel, joint: int) -> int:
    """How many joints lie between `joint` and the world: those of its body before it, and of every ancestor."""
    body = int(m.jnt_bodyid[joint])
    count = joint - int(m.body_jntadr[body])
    body = int(m.body_parentid[body])
    while body > 0:
        count += int(m.body_jntnum[body])
        body = int(m.body_parentid[body])
    return count


@dataclass(frozen=True)
class EnvMirror:
    """The mirror of one environment's policy and critic observations and of its actions."""

    policy: SignedPermutation
    critic: SignedPermutation
    actions: SignedPermutation


def env_mirror(env: SpotterEnv) -> EnvMirror:
    """Built from the environment's observation layout (`SpotterEnv._observations`); a one-line ValueError where
    the skill has no mirror (its commands' reflection unknown, or a gait clock, whose reflection is a phase shift)."""
    task = env.task
    if task.command_mirror is None:
        raise ValueError(f"skill {task.name!r} has no mirror of its commands: symmetry augmentation does not apply")
    if task.gait_period_s is not None:
        raise ValueError(f"skill {task.name!r} has a gait clock, which a mirror shifts by half a period: no symmetry")
    joints = joint_mirror(env.robot)
    joint_actions = joints.subset(host(env.action_index))
    assist_outputs = env.num_actions - env.num_joint_actions
    if assist_outputs not in (0, 6):
        raise ValueError(f"no mirror for {assist_outputs} assist outputs")
    # the learned spotter's two world-frame forces, left point first
    actions = [joint_actions] + ([SignedPermutation.swap_pairs(VECTOR)] if assist_outputs == 6 else [])
    # each block as its declaration names its reflection (`OBS_BLOCKS`, `CRITIC_BLOCKS`)
    reflect = {
        "axial": SignedPermutation.signs(*AXIAL),  # an angular velocity
        "roll_pitch": SignedPermutation.signs(-1.0, 1.0),
        "joints": joints,
        "joint_actions": joint_actions,
        "command": SignedPermutation.signs(*task.command_mirror),
        "heading": SignedPermutation.signs(-1.0),  # the heading turned
        "vector": SignedPermutation.signs(*VECTOR),
        "heading_velocity": SignedPermutation.signs(1.0, -1.0, -1.0),  # heading-frame vx, vy, yaw rate
        "scalar": SignedPermutation.identity(1),
        "per_foot": SignedPermutation.swap_pairs(np.ones(1)),
        "per_foot_vector": SignedPermutation.swap_pairs(VECTOR),
        "flight": SignedPermutation.signs(1.0, 1.0, 1.0, 1.0, -1.0),  # ..., yaw turned in the air
    }
    policy = [reflect[OBS_BLOCK_NAMED[name].reflect] for name, _, _ in env.observation_layout()]
    critic = policy + [reflect[block.reflect] for block in critic_blocks(task)]
    mirror = EnvMirror(
        SignedPermutation.concat(policy), SignedPermutation.concat(critic), SignedPermutation.concat(actions)
    )
    obs = env.get_observations()
    for name, perm in (("policy", mirror.policy), ("critic", mirror.critic)):
        if len(perm.index) != obs[name].shape[1]:  # the layout above has drifted from the environment's
            raise RuntimeError(f"the {name} mirror covers {len(perm.index)} entries of {obs[name].shape[1]}")
    return mirror
