"""`spotter export`: a trained policy as ONNX (joint outputs only, never the assistance) with its metadata.

The metadata (ONNX `metadata_props["spotter"]`, JSON) holds everything needed to run the policy elsewhere:
robot, joint names and order, the driven joints, kp, kd, default pose, action scale and clip, joint ranges,
torque and velocity limits, the observation layout with names, sizes and scales, control and physics dt, the
skill and its command layout, and the joints welded in training.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from spotter.train.checkpoint import LoadedPolicy, load_policy

METADATA_KEY = "spotter"
FORMAT = "spotter-policy/1"


def policy_metadata(p: LoadedPolicy) -> dict:
    env, robot, task, cfg = p.env, p.robot, p.task, p.config
    return {
        "format": FORMAT,
        "robot": robot.name,
        "robot_source": cfg.robot.source().as_dict(),  # the file and config to rebuild it from, with their hashes
        "skill": task.name,
        "lock_joints": list(cfg.robot.lock_joints),
        "joint_names": list(robot.joint_names),
        "action_joints": [robot.joint_names[i] for i in env.action_index],
        "kp": robot.kp.tolist(),
        "kd": robot.kd.tolist(),
        "default_pose": robot.home_joint_pos.tolist(),
        "joint_range": robot.joint_range.tolist(),
        "torque_limit": robot.torque_limit.tolist(),
        "velocity_limit": robot.velocity_limit.tolist(),
        "action_scale": task.action_scale,
        "action_clip": env.env_cfg.action_clip,
        "obs_layout": [{"name": n, "size": s, "scale": sc} for n, s, sc in env.observation_layout()],
        "obs_scales": dict(env.env_cfg.obs_scales),
        "command_names": list(task.command_names),
        "command_scale": env.command_scale.tolist(),
        "command_low": list(task.command_low),
        "command_high": list(task.command_high),
        "control_dt": env.dt,
        "gait_period_s": task.gait_period_s,
        "observe_heading": env.task.observe_heading,
        "heading_gain": task.heading_gain,
        "heading_max_rate": task.heading_max_rate,
        "target_filter_s": env.task.target_filter_s,
        "episode_length_s": task.episode_length_s,
        "fall_height": task.fall_height,  # the skill's fall test, for replays (`spotter play`)
        "fall_up_z": task.fall_up_z,
        "physics_dt": float(robot.model.opt.timestep),
        "substeps": robot.config.substeps,
        "eval_command": list(p.infos.get("eval_command") or []),
    }


def export_onnx(run_or_checkpoint: str, out: str | None = None) -> Path:
    import onnx
    import torch

    p = load_policy(run_or_checkpoint)
    model = p.model
    num_joint = p.env.num_joint_actions

    class JointPolicy(torch.nn.Module):
        """Normaliser + MLP mean, joint outputs only."""

        def __init__(self):
            super().__init__()
            self.normalizer = model.obs_normalizer
            self.mlp = model.mlp

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            return self.mlp(self.normalizer(obs))[:, :num_joint]

    module = JointPolicy().eval()
    obs_dim = sum(size for _, size, _ in p.env.observation_layout())
    path = (
        Path(out)
        if out
        else p.path.parent.parent / "policy.onnx"
        if p.path.parent.name == "checkpoints"
        else p.path.with_suffix(".onnx")
    )
    path.parent.mkdir(parents=True, exist_ok=True)  # as every other output: missing folders are made
    tmp = path.with_name(path.name + ".tmp")
    with torch.no_grad():
        torch.onnx.export(
            module,
            (torch.zeros(1, obs_dim),),
            str(tmp),
            input_names=["obs"],
            output_names=["actions"],
            dynamic_axes={"obs": {0: "batch"}, "actions": {0: "batch"}},
            opset_version=18,
            dynamo=False,
        )
    proto = onnx.load(str(tmp))
    entry = proto.metadata_props.add()
    entry.key, entry.value = METADATA_KEY, json.dumps(policy_metadata(p))
    onnx.save(proto, str(tmp))
    tmp.replace(path)
    return path


def torch_actions(run_or_checkpoint: str, obs: np.ndarray) -> np.ndarray:
    """The PyTorch policy's deterministic joint actions for raw observation rows (for comparisons)."""
    import torch
    from tensordict import TensorDict

    p = load_policy(run_or_checkpoint)
    critic_dim = p.env.get_observations()["critic"].shape[1]
    td = TensorDict(
        {"policy": torch.as_tensor(obs, dtype=torch.float32), "critic": torch.zeros(len(obs), critic_dim)},
        batch_size=[len(obs)],
    )
    with torch.no_grad():
        return p(td)[:, : p.env.num_joint_actions].numpy()
