"""The critic's observation: the policy's blocks, then privileged state that a real robot does not measure but the
simulator knows (the value function is only needed in training, so it may see more than the policy).

Declared once, in `CRITIC_BLOCKS`, as the policy's blocks are in `spotter.sim.policy_io.OBS_BLOCKS`: each block's
name, its value from the environment (scaled to order one by the robot's size), how a left-right mirror maps it
(`reflect`, read by `spotter.sim.mirror`) and whether a task has it. A new privileged signal is one entry here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from spotter.sim.arrays import Array

if TYPE_CHECKING:
    from spotter.sim.env import SpotterEnv
    from spotter.skills.base import TaskConfig


@dataclass(frozen=True)
class CriticBlock:
    """One privileged block: `value(env)` is (N, size); `reflect` names its mirror: "vector" (x, -y, z),
    "heading_velocity" (vx, -vy, -yaw rate), "scalar" (unchanged), "per_foot" (left and right swapped),
    "per_foot_vector" (swapped, each a vector), "flight" (unchanged but the yaw turned, negated)."""

    name: str
    value: Callable[[SpotterEnv], Array]
    reflect: str
    used: Callable[[TaskConfig], bool] = lambda task: True


def _feet_in_contact(env: SpotterEnv) -> Array:
    return env.arrays.xp.astype(env.state.foot_contact, env.arrays.float_dtype)


def _assist_level(env: SpotterEnv) -> Array:
    st = env.assistant.state
    return env.arrays.xp.astype(st.level * st.assisted, env.arrays.float_dtype)[:, None]


def flight_state(env: SpotterEnv) -> Array:
    """(N, 5) the jumps' history: airborne, flights completed (0, 1, 2 or more, over 2), time since the last landing
    (capped at 2 s, over 2 s), the best apex rise of the completed flights over the leg length, yaw turned in the
    air over pi."""
    f, xp, dtype = env.flight, env.arrays.xp, env.arrays.float_dtype
    return xp.stack(
        [
            xp.astype(f.airborne, dtype),
            xp.astype(xp.clip(f.flights, None, 2), dtype) / 2.0,
            xp.clip(f.since_landing, None, 2.0) / 2.0,
            f.jump_apex / env.scale.leg_length,
            f.yaw_in_air / np.pi,
        ],
        axis=1,
    )


# In order, after the policy's blocks.
CRITIC_BLOCKS = (
    CriticBlock("torso_linvel_over_leg", lambda e: e.state.torso_linvel / e.scale.leg_length, "vector"),
    CriticBlock("filtered_velocity", lambda e: e.filtered_velocity / e._filtered_velocity_scale, "heading_velocity"),
    CriticBlock(
        "torso_height_over_leg", lambda e: (e.state.torso_pos[:, 2:3] - e.home_torso_z) / e.scale.leg_length, "scalar"
    ),
    CriticBlock("feet_in_contact", _feet_in_contact, "per_foot"),
    CriticBlock("foot_height_over_leg", lambda e: e.state.foot_pos[:, :, 2] / e.scale.leg_length, "per_foot"),
    CriticBlock(
        "assist_force_over_weight",
        lambda e: e.arrays.xp.reshape(e.assist_force, (e.num_envs, 6)) / e.scale.weight,
        "per_foot_vector",
    ),
    CriticBlock("assist_level", _assist_level, "scalar"),
    CriticBlock("flight_state", flight_state, "flight", lambda task: task.critic_flight_state),
)


def critic_blocks(task: TaskConfig) -> list[CriticBlock]:
    """The privileged blocks that `task`'s critic has, in order."""
    return [b for b in CRITIC_BLOCKS if b.used(task)]


def critic_observation(env: SpotterEnv, policy: Array) -> Array:
    """(N, policy + privileged) the critic's observation: the clean policy observation, then each block."""
    return env.arrays.xp.concat([policy] + [b.value(env) for b in critic_blocks(env.task)], axis=1)
