"""Assistive forces at the right points, and training, resume, eval and plot end to end on the CPU."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from spotter.assist import AssistConfig
from spotter.cli import main
from spotter.host import numpy_simd
from spotter.sim.policy_io import quat_yaw
from spotter.sim.state import heading_direction
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import make_task


def assisted_env(robot, mode="learned", n=2, **kw):
    return SpotterEnv(robot, make_task("walk", robot), EnvConfig(num_envs=n), assist=AssistConfig(mode=mode, **kw))


def test_full_weight_holds_the_robot_up_in_the_air(robots):
    robot = robots["kxr"]
    env = assisted_env(robot, n=2)
    env.sim.qpos[:, 2] += 0.05  # lift off the floor
    env.sim.forward()
    env.state = env._read()
    action = torch.zeros(2, env.num_actions)
    action[:, env.num_joint_actions + 2] = 50.0  # tanh -> 1: each point lifts beta m g = 0.5 m g
    action[:, env.num_joint_actions + 5] = 50.0
    action[1, env.num_joint_actions :] = 0.0  # env 1 unassisted: falls
    z0 = env.sim.qpos[:, 2].copy()
    for _ in range(10):
        env.step(action)
    np.testing.assert_allclose(
        env.assist_force[0].sum(axis=0), [0, 0, robot.weight], rtol=1e-3
    )  # tanh(5) at the action clip
    assert abs(env.sim.qpos[0, 2] - z0[0]) < 0.01  # held: well under the 0.5 g t^2 = 0.02 m drop of a free fall
    assert env.sim.qpos[1, 2] < z0[1] - 0.02 or bool(env.state.foot_contact[1].any())
    # the force acts at the assist sites: xfrc_applied holds F and (site - com) x F on the torso
    xf = env.sim.xfrc_applied[0, robot.torso_body]
    assert xf[2] == pytest.approx(robot.weight, rel=1e-3)


def test_stage3_forces_exactly_zero(robots):
    env = assisted_env(robots["kxr"], n=3)
    env.apply_curriculum(level=0.0, unassisted_share=1.0, penalty=0.0)
    env.step(torch.full((3, env.num_actions), 3.0))
    assert np.all(env.assist_force == 0.0) and np.all(env.sim.xfrc_applied == 0.0)


def test_handover_share_and_horizontal_bound(robots):
    env = assisted_env(robots["kxr"], n=4)
    env.apply_curriculum(level=1.0, unassisted_share=0.5, penalty=1.0)
    assert env.assistant.state.assisted.tolist() == [False, False, True, True]
    assert env.reward_terms["assistance"].weight == -1.0
    env.step(torch.full((4, env.num_actions), 50.0))
    f = env.assist_force
    assert np.all(f[:2] == 0.0)
    bound = 0.5 * robots["kxr"].weight
    np.testing.assert_allclose(f[2, 0], [0.3 * bound, 0.3 * bound, bound], rtol=1e-3)


def test_a_lifting_only_spotter_has_no_horizontal_force(robots):
    env = assisted_env(robots["kxr"], n=2, horizontal_share=0.0)
    env.step(torch.full((2, env.num_actions), -50.0))
    f = env.assist_force
    assert np.all(f[..., :2] == 0.0)
    np.testing.assert_allclose(f[..., 2], -0.5 * robots["kxr"].weight, rtol=1e-3)


def test_the_pd_lead_pulls_towards_the_commanded_velocity(robots):
    robot = robots["kxr"]
    env = assisted_env(robot, mode="pd", n=2, pd_lead_gain=2.0, pd_tilt_gain=0.0, pd_height_gain=0.0, pd_damping=0.0)
    env.command[:] = [[0.1, 0.0, 0.0], [0.0, -0.1, 0.0]]
    yaw = np.pi / 2  # env 1 faces world +y: its commanded "right" is world +x
    env.sim.qpos[1, 3:7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    env.sim.forward()
    env.state = env._read()
    f = env.assistant.forces(np.zeros((2, 0)), env)
    pull = 0.5 * robot.weight / 9.81 * 2.0 * 0.1  # per point, the robot standing still
    np.testing.assert_allclose(f[0, :, :2], [[pull, 0.0]] * 2, atol=1e-6)
    np.testing.assert_allclose(f[1, :, :2], [[pull, 0.0]] * 2, atol=1e-6)


def test_heading_direction_is_the_cos_and_sin_of_the_yaw():
    q = np.random.default_rng(0).normal(size=(200, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    yaw = quat_yaw(q)
    np.testing.assert_allclose(heading_direction(q), np.stack([np.cos(yaw), np.sin(yaw)], axis=1), atol=1e-12)
    straight_up = [[np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0]]  # pitched 90 degrees: no heading, atan2(0, 0)
    np.testing.assert_allclose(heading_direction(np.array(straight_up)), [[1.0, 0.0]], atol=1e-12)


STEP_KXR_WALK = """
import hashlib, numpy as np, torch
from dataclasses import replace
from spotter.config.run import resolve_run
from spotter.train.trainer import build_env
cfg = resolve_run("walk/kxr")
env = build_env(replace(cfg, env=replace(cfg.env, num_envs=16)), training=True)
g = torch.Generator().manual_seed(0)
for _ in range(100):
    env.step(0.5 * torch.randn(env.num_envs, env.num_actions, generator=g))
print(hashlib.sha256(np.ascontiguousarray(env.sim.qpos).tobytes()).hexdigest())
"""


@pytest.mark.slow
def test_the_pd_prior_steps_the_same_with_numpys_avx2_kernels():
    """kxr's walk (the PD prior's forces act on the physics) on NumPy's AVX-512 kernels and on its AVX2 ones, which
    a CPU without AVX-512 runs: the same states to the bit, so a seed trains the same on both kinds of CPU."""
    wide = [f for f in numpy_simd() or [] if f == "X86_V4" or f.startswith("AVX512")]
    if not wide:
        pytest.skip("NumPy runs no AVX-512 kernels here: nothing to compare")

    def final_state(**env: str) -> str:
        run = subprocess.run(
            [sys.executable, "-c", STEP_KXR_WALK], env=os.environ | env, capture_output=True, text=True, timeout=300
        )
        assert run.returncode == 0, run.stderr
        return run.stdout.strip()

    assert final_state() == final_state(NPY_DISABLE_CPU_FEATURES=",".join(wide))


def test_the_pd_prior_holds_at_zero_outputs_and_learns_the_correction(robots):
    """assist.prior pd: zero assist outputs give exactly the scheduled hold; outputs add to it, clipped per axis."""
    robot = robots["kxr"]
    envs = [assisted_env(robot, mode=m, n=2, prior=p) for m, p in (("pd", "none"), ("learned", "pd"))]
    for env in envs:
        env.sim.qpos[:, 2] -= 0.02  # sunk under the home height and tilted: the hold lifts and pushes back
        env.sim.qpos[:, 3:7] = [np.cos(0.1), np.sin(0.1), 0.0, 0.0]
        env.sim.forward()
        env.state = env._read()
    hold = envs[0].assistant.forces(np.zeros((2, 0)), envs[0])
    assert hold[0, :, 2].min() > 0 and np.abs(hold[0, :, 1]).min() > 0
    actions = np.zeros((2, 6))
    actions[1] = [0.0, 0.0, -50.0, 50.0, 0.0, 0.0]  # env 1: drop the left lift, push the right point along x
    f = envs[1].assistant.forces(actions, envs[1])
    bound = 0.5 * robot.weight
    np.testing.assert_allclose(f[0], hold[0], atol=1e-9)  # zero outputs: the hold
    np.testing.assert_allclose(f[1, 0, 2], max(hold[1, 0, 2] - bound, -bound), atol=1e-6)  # the lift cancelled
    np.testing.assert_allclose(f[1, 1, 0], min(hold[1, 1, 0] + 0.3 * bound, bound), atol=1e-6)
    envs[1].apply_curriculum(level=0.0, unassisted_share=0.0, penalty=0.0)  # Stage 3: the hold goes too
    assert np.all(envs[1].assistant.forces(actions, envs[1]) == 0.0)


def test_a_roll_righting_hold_leaves_a_forward_lean_alone(robots):
    """--pd-tilt-roll: a torso pitched forward gets no push back, one rolled sideways does (the full one's)."""
    robot = robots["kxr"]
    envs = {
        roll: assisted_env(robot, mode="pd", n=2, pd_tilt_roll_only=roll, pd_height_gain=0.0, pd_damping=0.0)
        for roll in (False, True)
    }
    for env in envs.values():
        env.sim.qpos[0, 3:7] = [np.cos(0.1), 0.0, np.sin(0.1), 0.0]  # env 0: pitched forward about y
        env.sim.qpos[1, 3:7] = [np.cos(0.1), np.sin(0.1), 0.0, 0.0]  # env 1: rolled about x
        env.sim.forward()
        env.state = env._read()
    full = envs[False].assistant.forces(np.zeros((2, 0)), envs[False])
    roll = envs[True].assistant.forces(np.zeros((2, 0)), envs[True])
    assert np.abs(full[0, :, 0]).min() > 0.01 * robot.weight  # the full hold pushes a forward lean back
    np.testing.assert_allclose(roll[0], 0.0, atol=1e-9)
    np.testing.assert_allclose(roll[1], full[1], atol=1e-9)


def test_allowance_makes_the_spotter_never_cost_more_than_it_pays(robots):
    """Assistance penalty + allowance = k_T (cap - |F|) / (m g): zero at the largest force the cap allows, k_T x
    cap where the robot goes unhelped, nothing for the unassisted environments."""
    env = assisted_env(robots["kxr"], n=3)
    env.apply_curriculum(level=0.6, unassisted_share=1 / 3, penalty=2.0, allowance=1.0)
    assert env.reward_terms["assist_allowance"].weight == 2.0
    action = torch.zeros(3, env.num_actions)
    action[1, env.num_joint_actions :] = 50.0  # env 1: the largest force in every axis; env 2: none
    env.step(action)
    terms = env.last_terms
    per_point = 0.5 * np.sqrt(0.3**2 + 0.3**2 + 1.0)  # largest |F| per point at level 1, over m g
    total = terms["assistance"] + terms["assist_allowance"]
    np.testing.assert_allclose(total, [0.0, 0.0, 2.0 * 2 * per_point * 0.6 * env.dt], atol=1e-5)  # tanh(5) < 1
    assert terms["assist_allowance"][0] == 0.0  # unassisted: no spotter, no allowance
    env.apply_curriculum(level=0.6, unassisted_share=0.0, penalty=2.0, allowance=0.0)  # the ablation
    assert env.reward_terms["assist_allowance"].weight == 0.0


def test_pd_assistant_lifts_a_sagging_robot(robots):
    env = assisted_env(robots["kxr"], mode="pd", n=1)
    assert env.num_actions == env.num_joint_actions  # not learned: no extra outputs
    env.sim.qpos[:, 2] -= 0.03
    env.sim.forward()
    env.state = env._read()
    env.step(torch.zeros(1, env.num_actions))
    assert env.assist_force[0, :, 2].min() > 0


def _train(tmp_path: Path, name: str, iterations: int, assist: str = "learned", extra: tuple[str, ...] = ()) -> Path:
    sets = ("eval.every=2", "eval.episodes=2", f"assist.mode={assist}")
    code = main(
        ["train", "--iterations", str(iterations), "--num-envs", "8", "--runs", str(tmp_path), "--name", name]
        + [a for s in sets for a in ("--set", s)]
        + list(extra)
    )
    assert code == 0
    return tmp_path / name


@pytest.mark.slow
def test_every_evaluated_iteration_keeps_its_checkpoint(tmp_path):
    run = _train(tmp_path, "r3", 3)  # evaluations at 2 (and the final one); periodic checkpoints only every 50
    assert sorted(p.name for p in (run / "checkpoints").glob("model_*.pt")) == ["model_2.pt", "model_3.pt"]


def test_sigterm_stops_after_the_iteration_with_a_checkpoint(tmp_path, monkeypatch, capsys):
    import os
    import signal

    from spotter.train.trainer import Trainer

    log_iteration = Trainer._log_iteration

    def log_and_signal(self, *args):
        if self.iteration == 2:
            os.kill(os.getpid(), signal.SIGTERM)  # as `kill` or a cluster's scheduler would
        return log_iteration(self, *args)

    monkeypatch.setattr(Trainer, "_log_iteration", log_and_signal)
    evals = ["--set", "eval.every=1", "--set", "eval.episodes=1", "--set", "eval.duration_s=0.2"]
    code = main(["train", "--iterations", "50", "--num-envs", "4", *evals, "--runs", str(tmp_path)])
    assert code == 130
    run = next(tmp_path.iterdir())
    summary = json.loads((run / "summary.json").read_text())
    assert summary["stopped_early"] and summary["iterations"] == 2
    assert torch.load(run / "checkpoints" / "latest.pt", weights_only=False)["iter"] == 2
    out = capsys.readouterr().out
    # no final evaluation for a stopped run, but the last periodic one is reported
    assert "spotter train --resume" in out and "last evaluation: iteration " in out
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handlers are put back


def test_two_iteration_training_run_and_resume_keeps_stage(tmp_path):
    run = _train(tmp_path, "r", 2)
    for item in ("config.toml", "metrics.jsonl", "evals.jsonl", "summary.json", "hosts.jsonl", "checkpoints/latest.pt"):
        assert (run / item).exists(), item
    assert list((run / "tb").iterdir())
    assert _recorded(run)["ppo"]["init_std"] == 0.3  # the walk's noise
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in rows] == [1, 2]
    assert {
        "Curriculum/stage",
        "Curriculum/assist_left_over_mg",
        "Perf/steps_per_s",
        "Episode_Reward/command_tracking",
    } <= set(rows[0]) or "Curriculum/stage" in rows[0]
    data = torch.load(run / "checkpoints" / "latest.pt", weights_only=False)
    cur = data["infos"]["curriculum"]["state"]
    cur["stage"], cur["stage_start"], cur["level"] = 2, 2, 0.7  # as if Stage 2 had begun
    torch.save(data, run / "checkpoints" / "latest.pt")
    with open(run / "metrics.jsonl", "a") as f:  # as if the run had died after iterating past its checkpoint
        f.write(json.dumps({"iteration": 3, "died": True}) + "\n" + '{"iteration": 4, "cut sh')
    assert main(["train", "--resume", str(run), "--iterations", "3"]) == 0
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in rows] == [1, 2, 3] and "died" not in rows[-1]
    assert rows[-1]["Curriculum/stage"] == 2
    assert json.loads((run / "summary.json").read_text())["stage"] == 2
    hosts = [json.loads(line) for line in (run / "hosts.jsonl").read_text().splitlines()]
    assert [h["from_iteration"] for h in hosts] == [0, 2] and all(h["processes"] == 1 for h in hosts)
    assert {"cpu", "simd", "torch", "mujoco", "spotter_commit"} <= set(hosts[0])
    assert hosts[0]["physics"] == "mujoco on cpu"


@pytest.mark.slow
def test_held_gait_rolls_a_checkpoint_out_held_and_alone(tmp_path):
    import importlib.util

    from spotter.train.checkpoint import load_policy

    spec = importlib.util.spec_from_file_location("held_gait", Path(__file__).parents[1] / "scripts" / "held_gait.py")
    held_gait = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(held_gait)
    loaded = load_policy(str(_train(tmp_path, "held", 1, extra=("--set", "assist.prior=none"))))
    held, alone = (
        held_gait.rollout(loaded, loaded.config, loaded.robot, h, (0.15, 0, 0), 0.2, 2) for h in (True, False)
    )
    assert held["lift"] > 0.3  # the spotter starts by holding 0.25 m g at each point
    assert alone["lift"] == 0.0 and alone["push"] == 0.0 and alone["episodes"] == 2


def test_noisy_eval_adds_the_policy_s_own_exploration_noise(tmp_path):
    import importlib.util

    from spotter.train.checkpoint import load_policy

    spec = importlib.util.spec_from_file_location("noisy_eval", Path(__file__).parents[1] / "scripts" / "noisy_eval.py")
    noisy_eval = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(noisy_eval)
    loaded = load_policy(str(_train(tmp_path, "noisy", 1, assist="none")))
    obs = loaded.env.get_observations()
    mean = loaded(obs)
    torch.testing.assert_close(noisy_eval.NoisyPolicy(loaded, 0.0, seed=1)(obs), mean)
    spread = torch.stack([noisy_eval.NoisyPolicy(loaded, 1.0, seed=k)(obs) - mean for k in range(200)])
    std = loaded.model.distribution.std_param.detach()
    torch.testing.assert_close(spread.std(dim=0)[0], std, rtol=0.15, atol=0.0)


@pytest.mark.slow
def test_plain_ppo_eval_and_plot(tmp_path, capsys):
    run = _train(tmp_path, "plain", 2, assist="none")
    capsys.readouterr()
    assert main(["eval", str(run), "--episodes", "3", "--duration", "1", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert {"skill", "episodes", "fall_rate", "success_rate", "speed_mean", "speed_cmd"} <= set(result)
    assert result["episodes"] == 3 and 0.0 <= result["fall_rate"] <= 1.0
    assert (run / "eval.json").is_file()
    assert main(["plot", str(run)]) == 0
    assert (run / "plots" / "assist_trend.png").stat().st_size > 1000
    assert (run / "plots" / "learning_curves.png").stat().st_size > 1000


@pytest.mark.slow
def test_eval_best_takes_the_run_s_best_evaluated_checkpoint(tmp_path, capsys):
    run = _train(tmp_path, "best", 4, assist="none")
    evals = [json.loads(line) for line in (run / "evals.jsonl").read_text().splitlines()]
    assert {e["iteration"] for e in evals} == {2, 4}
    evals[0]["success_rate"] = 1.0  # iteration 2 now scored best
    (run / "evals.jsonl").write_text("".join(json.dumps(e) + "\n" for e in evals))
    capsys.readouterr()
    assert main(["eval", str(run), "--best", "--episodes", "2", "--duration", "1", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["checkpoint_iteration"] == 2 and "model_2.pt" in captured.err
    assert json.loads((run / "eval_best.json").read_text())["checkpoint_iteration"] == 2
    assert not (run / "eval.json").exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["train", "--num-envs", "0"],
        ["train", "--set", "curriculum.threshold=1.5"],
        ["train", "--set", "assist.horizontal_share=1.5"],
        ["train", "--set", "assist.pd_lead_gain=-1"],
        ["train", "--set", "assist.catch_tilt_deg=[15, 35]", "--iterations", "1"],  # deleted: measured not to help
        ["train", "--set", "assist.prior=magic", "--iterations", "1"],
        ["train", "--robot", "nobody", "--iterations", "1"],
        ["train", "fly", "--iterations", "1"],
        ["train", "--set", "ppo.entropy=0", "--iterations", "1"],
        ["train", "--set", "ppo.num_mini_batches=2.5", "--iterations", "1"],
        ["train", "--resume", "/no/such/run"],
        ["eval", "/no/such/run"],
        ["eval", "/no/such/run", "--command", "fast"],
        ["eval", "/no/such/run", "--best"],
        ["plot", "/no/such/run"],
    ],
)
def test_bad_cli_values_exit_2(argv, capsys, tmp_path):
    try:
        code = main(argv + ["--runs", str(tmp_path)] if argv[0] == "train" else argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert "error" in err and "Traceback" not in err


def _recorded(run: Path) -> dict:
    import tomllib

    return tomllib.loads((run / "config.toml").read_text())


def test_jump_trains_with_its_preset_s_exploration_noise_and_set_overrides_it(tmp_path):
    from spotter.config.run import resolve_run
    from spotter.train.trainer import Trainer

    def recorded_std(name: str, extra: list[str]) -> float:
        args = ["train", "jump", "--iterations", "1", "--num-envs", "8", "--set", "eval.every=0"]
        assert main(args + extra + ["--runs", str(tmp_path), "--name", name]) == 0
        return _recorded(tmp_path / name)["ppo"]["init_std"]

    assert recorded_std("preset", []) == 0.15
    assert recorded_std("set", ["--set", "ppo.init_std=0.05"]) == 0.05
    cfg = resolve_run("jump", sets=("env.num_envs=4",))
    trainer = Trainer(cfg, tmp_path / "direct", quiet=True)
    joint_std = trainer.alg.get_policy().distribution.std_param.data[: trainer.env.num_joint_actions]
    torch.testing.assert_close(joint_std, torch.full_like(joint_std, 0.15))


def test_the_presets_curriculum_settings_come_before_set(tmp_path):
    args = ["train", "spin_jump", "--iterations", "1", "--num-envs", "4", "--set", "eval.every=0"]
    assert main(args + ["--runs", str(tmp_path), "--name", "preset"]) == 0
    got = _recorded(tmp_path / "preset")["curriculum"]
    assert (got["ramp_iterations"], got["stage2_max_iterations"]) == (900, 1200)
    assert main(args + ["--runs", str(tmp_path), "--name", "set", "--set", "curriculum.ramp_iterations=100"]) == 0
    assert _recorded(tmp_path / "set")["curriculum"]["ramp_iterations"] == 100


def test_the_spotter_starts_with_the_presets_initial_support(tmp_path):
    from spotter.config.run import resolve_run
    from spotter.train.trainer import Trainer

    for preset, support in (("jump", 0.1), ("spin_jump", 0.17), ("walk/jaxon", 0.25)):
        cfg = resolve_run(preset, sets=("env.num_envs=2",))
        run = tmp_path / preset.replace("/", "-")
        trainer = Trainer(cfg, run, quiet=True)
        assert _recorded(run)["ppo"]["assist_init_support"] == support
        bias = trainer.alg.get_policy().mlp[-1].bias.detach()  # the outputs' mean force at zero input
        nj = trainer.env.num_joint_actions
        lift = torch.tanh(bias[[nj + 2, nj + 5]]) * 0.5  # over m g, beta 0.5
        torch.testing.assert_close(lift, torch.full_like(lift, support))
    cfg = resolve_run("walk/kxr", sets=("env.num_envs=2",))  # the PD prior is the initial support: no learned lift
    assert cfg.assist.prior == "pd"
    bias = Trainer(cfg, tmp_path / "prior", quiet=True).alg.get_policy().mlp[-1].bias.detach()
    assert torch.all(bias[[-4, -1]] == 0.0)  # the two vertical corrections
