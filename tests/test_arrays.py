"""The environment's array-API code gives the same rewards, observations, trackers and assist forces on NumPy and
on torch for the same states (issue 26, point 2).

A NumPy environment is stepped with random actions; at several steps a torch mirror of it is made (every array
it holds, in float64 torch tensors on the CPU) and both compute the same things. float64 on both sides: what is
left is the libraries' last-bit rounding of transcendental functions, so the tolerance is 1e-10.
"""

from __future__ import annotations

import copy
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from spotter.assist import AssistConfig
from spotter.config.run import preset_task
from spotter.sim.arrays import Arrays, Random, host, namespace
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.sim.state import StateReader

TOL = 1e-10
TORCH64 = Arrays(namespace(torch.zeros(0)), torch.device("cpu"), torch.float64)


def _to_torch(obj, names: list[str] | None = None):
    """A shallow copy of `obj` with each NumPy array attribute (and dict of arrays) as a torch tensor copy."""
    twin = copy.copy(obj)
    for k, v in vars(obj).items():
        if names is not None and k not in names:
            continue
        if isinstance(v, np.ndarray):
            setattr(twin, k, torch.from_numpy(v.copy()))
        elif isinstance(v, dict) and v and all(isinstance(x, np.ndarray) for x in v.values()):
            setattr(twin, k, {n: torch.from_numpy(x.copy()) for n, x in v.items()})
        elif k == "xp":
            setattr(twin, k, TORCH64.xp)
    return twin


def _mirror(env: SpotterEnv) -> SpotterEnv:
    """The environment with everything the step computes from on torch: its buffers, trackers, assistant switches,
    state snapshot and the simulation arrays the assistant reads."""
    twin = _to_torch(env)
    twin.arrays = TORCH64
    twin.flight, twin.feet = _to_torch(env.flight), _to_torch(env.feet)
    twin.heading = None if env.heading is None else _to_torch(env.heading)
    twin.target_filter = _to_torch(env.target_filter)
    twin.assistant = _to_torch(env.assistant)
    twin.assistant.arrays = TORCH64
    twin.assistant.state = _to_torch(env.assistant.state)
    sim = env.sim
    twin.sim = SimpleNamespace(
        **{k: torch.from_numpy(getattr(sim, k).copy()) for k in ("qpos", "qvel", "site_xpos", "xipos", "xfrc_applied")}
    )
    s = env.state
    twin.reader = StateReader(env.robot, TORCH64)
    twin.state = twin.reader.read(*(torch.from_numpy(x) for x in (s.sd, s.qpos, s.qvel, s.torque)))
    twin.rng = Random(TORCH64, 0)
    return twin


def _close(a, b, what: str) -> None:
    a, b = host(a), host(b)
    assert a.shape == b.shape, what
    if a.dtype == bool:
        np.testing.assert_array_equal(a, b, err_msg=what)
    else:
        np.testing.assert_allclose(b, a, rtol=TOL, atol=TOL, err_msg=what)


def _compare_step(env: SpotterEnv, twin: SpotterEnv, actions: np.ndarray) -> int:
    """Both compute one step's trackers, assist forces, rewards and observations; returns the values compared."""
    compared = 0
    for tracker in ("feet", "flight"):
        getattr(env, tracker).update(env.state)
        getattr(twin, tracker).update(twin.state)
        for k, v in vars(getattr(env, tracker)).items():
            if isinstance(v, np.ndarray):
                _close(v, getattr(getattr(twin, tracker), k), f"{tracker}.{k}")
                compared += v.size
    env.sim.xfrc_applied[:] = 0.0
    twin.sim.xfrc_applied[:] = 0.0
    joint = env.num_joint_actions
    f_np = env.assistant.forces(actions[:, joint:], env)
    f_t = twin.assistant.forces(torch.from_numpy(actions[:, joint:].copy()), twin)
    _close(f_np, f_t, "assist forces")
    _close(env.sim.xfrc_applied, twin.sim.xfrc_applied, "xfrc_applied")
    env.assist_force, twin.assist_force = f_np, f_t
    policy_np, targets_np = env._joint_targets(actions[:, :joint])
    policy_t, targets_t = twin._joint_targets(torch.from_numpy(actions[:, :joint].copy()))
    _close(policy_np, policy_t, "policy targets")
    _close(targets_np, targets_t, "joint targets")
    total_np, terms_np = env._rewards()
    total_t, terms_t = twin._rewards()
    assert set(terms_np) == set(terms_t)
    for name in terms_np:
        _close(terms_np[name], terms_t[name], f"reward {name}")
    _close(total_np, total_t, "total reward")
    _close(env._fallen(env.state), twin._fallen(twin.state), "fallen")
    for group in ("policy", "critic"):
        a, b = env._observations()[group], twin._observations()[group]
        np.testing.assert_allclose(b.numpy(), a.numpy(), rtol=1e-6, atol=1e-6, err_msg=group)  # float32 both
        compared += a.numel()
    return compared + sum(v.size for v in terms_np.values())


@pytest.mark.parametrize(
    ("preset", "assist"),
    [
        ("walk/kxr", AssistConfig(prior="pd", pd_tilt_roll_only=True, pd_lead_gain=8.0)),
        ("jump", AssistConfig()),
        ("spin_jump", AssistConfig(mode="pd")),
        ("walk_clock", AssistConfig(mode="none")),  # the gait clock and its schedule reward
    ],
)
def test_numpy_and_torch_compute_the_same_step(robots, preset, assist):
    skill = preset.split("/")[0]
    robot = robots["kxr"]
    task = preset_task(skill, robot)
    env = SpotterEnv(robot, task, EnvConfig(num_envs=6, nthread=1, seed=3), assist=assist)
    rng = np.random.default_rng(0)
    compared = 0
    for k in range(30):
        actions = rng.standard_normal((env.num_envs, env.num_actions))
        if k % 10 == 9:  # after some steps of motion: feet off the floor, forces on, commands resampled
            compared += _compare_step(env, _mirror(env), actions)
        env.step(torch.from_numpy(actions.astype(np.float32)))
    assert compared > 1000


def test_random_streams_draw_on_their_device():
    for arrays in (Arrays.numpy(), Arrays.tensors("cpu")):
        r = Random(arrays, 5)
        u, g = r.random((4, 3)), r.standard_normal((2,))
        e, i = r.exponential(2.0, 5), r.integers(0, 3, 7)
        assert namespace(u) is arrays.xp and u.shape == (4, 3) and g.shape == (2,)
        assert host(e).min() > 0 and set(host(i).tolist()) <= {0, 1, 2}
        state = r.state_dict()
        first = host(r.random((3,))).copy()
        r.load_state_dict(state)
        np.testing.assert_array_equal(host(r.random((3,))), first)  # a checkpoint resumes the stream
    # the NumPy stream is NumPy's Generator itself: runs recorded before the wrapper reproduce
    np.testing.assert_array_equal(Random(Arrays.numpy(), 7).random((2, 2)), np.random.default_rng(7).random((2, 2)))
