"""Training: rsl-rl-lib's PPO on the batched environment, with the assistive force curriculum around it.

The loop is rsl-rl's OnPolicyRunner loop (act, step, process_env_step, compute_returns, update) with what a
curriculum needs between iterations: statistics for the stage logic, a periodic *unassisted* evaluation with
the skill's success criteria, budgets by iterations, env steps or wall time, atomic checkpoints that carry
the curriculum state, TensorBoard scalars and a progress line.

Run folder:  config.json  metrics.jsonl (one line per iteration)  evals.jsonl  checkpoints/{latest,model_N}.pt
             tb/ (TensorBoard)  plots/ (spotter plot)
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

from spotter.assist import AssistConfig
from spotter.assist.curriculum import Curriculum, CurriculumConfig, IterationStats
from spotter.errors import SpotterError
from spotter.evaluate import evaluate, summary_line
from spotter.files import atomic_write_text
from spotter.gait import MAX_FALL_RATE
from spotter.robots import Robot
from spotter.robots.source import RobotSource
from spotter.robustness import RobustnessConfig
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import make_task


@dataclass
class PPOConfig:
    learning_rate: float = 1e-3
    num_learning_epochs: int = 4
    num_mini_batches: int = 4
    clip_param: float = 0.2
    gamma: float = 0.99
    lam: float = 0.95
    entropy_coef: float = 0.004
    desired_kl: float = 0.01
    max_grad_norm: float = 1.0
    actor_hidden: tuple[int, ...] = (128, 128)
    critic_hidden: tuple[int, ...] = (128, 128)
    init_std: float | None = None  # exploration noise of the joint actions at the start (None: the skill's)
    assist_init_std: float = 0.1  # exploration noise of the 6 assist outputs: no random shoves at the start
    # each assist point's initial mean upward force over m g (None: the skill's, TaskConfig.assist_init_support)
    assist_init_support: float | None = None
    num_steps_per_env: int = 24


@dataclass
class TrainConfig:
    robot: str = "kxr"  # a built-in name or the robot file's absolute path
    skill: str = "walk"
    # the robot file's config and both files' SHA-256 (`RobotSource`): eval, export, play and --resume check them
    robot_config: str | None = None
    robot_sha256: str | None = None
    robot_config_sha256: str | None = None
    lock_joints: list[str] = field(default_factory=list)
    seed: int = 0
    env: EnvConfig = field(default_factory=lambda: EnvConfig(num_envs=128))
    assist: AssistConfig = field(default_factory=AssistConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    max_iterations: int | None = None
    max_env_steps: int | None = None
    max_wall_s: float | None = None
    # the reward weights (spotter train records every term; older runs recorded only the changed ones)
    reward_weights: dict[str, float] = field(default_factory=dict)
    eval_every: int = 50  # iterations between unassisted evaluations (0: never)
    eval_episodes: int = 16
    eval_duration_s: float | None = None  # None: the skill's (20 s of walking, a jump's episode)
    eval_command: tuple[float, ...] | None = None  # None: the skill's default evaluation command
    checkpoint_every: int = 50

    def to_dict(self) -> dict:
        return asdict(self)

    def robot_source(self) -> RobotSource:
        return RobotSource(self.robot, self.robot_config, self.robot_sha256, self.robot_config_sha256)

    def load_robot(self) -> Robot:
        """The run's robot (its file checked against the recorded hash), with the run's welded joints."""
        return self.robot_source().load(lock=self.lock_joints)

    @staticmethod
    def from_dict(d: dict) -> "TrainConfig":
        d = dict(d)
        env = dict(d["env"])
        env["robustness"] = RobustnessConfig.from_dict(env.get("robustness"))
        env.setdefault("observe_heading", False)  # runs from before the heading observation did not see it
        env.setdefault("target_filter_s", 0.0)  # nor the joint-target filter
        d["env"] = EnvConfig(**env)
        d["assist"] = AssistConfig(**d["assist"])
        d["curriculum"] = CurriculumConfig(**d["curriculum"])
        ppo = dict(d["ppo"])
        ppo["actor_hidden"], ppo["critic_hidden"] = tuple(ppo["actor_hidden"]), tuple(ppo["critic_hidden"])
        d["ppo"] = PPOConfig(**ppo)
        if d.get("eval_command") is not None:
            d["eval_command"] = tuple(d["eval_command"])
        return TrainConfig(**d)


SEED_EVAL_SPEED = 0.2  # [m/s] the seed's walk evaluation command
EVAL_SHARE_OF_MAX = 0.75  # a robot too small for it walks at this share of its top commanded speed


def default_eval_command(skill: str, robot: Robot) -> tuple[float, ...]:
    """walk: the seed's 0.2 m/s forward, or 3/4 of the robot's top commanded speed if that is less (kxr: 0.15 m/s);
    jumps: the middle of the range."""
    task = make_task(skill, robot)
    if skill in ("walk", "walk_clock"):
        return (round(min(SEED_EVAL_SPEED, EVAL_SHARE_OF_MAX * task.command_high[0]), 3), 0.0, 0.0)
    return tuple(0.5 * (lo + hi) for lo, hi in zip(task.command_low, task.command_high))


def rsl_config(cfg: TrainConfig) -> dict:
    p = cfg.ppo
    return {
        "num_steps_per_env": p.num_steps_per_env,
        "save_interval": 10**9,  # checkpoints are written by the trainer, atomically
        "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "algorithm": {
            "class_name": "PPO",
            "learning_rate": p.learning_rate,
            "num_learning_epochs": p.num_learning_epochs,
            "num_mini_batches": p.num_mini_batches,
            "clip_param": p.clip_param,
            "gamma": p.gamma,
            "lam": p.lam,
            "entropy_coef": p.entropy_coef,
            "desired_kl": p.desired_kl,
            "max_grad_norm": p.max_grad_norm,
            "schedule": "adaptive",
        },
        "actor": {
            "class_name": "MLPModel",
            "hidden_dims": list(p.actor_hidden),
            "activation": "elu",
            "obs_normalization": True,
            "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": p.init_std},
        },
        "critic": {
            "class_name": "MLPModel",
            "hidden_dims": list(p.critic_hidden),
            "activation": "elu",
            "obs_normalization": True,
        },
    }


def make_runner(env: SpotterEnv, cfg: TrainConfig):
    """rsl-rl's OnPolicyRunner (PPO, models, storage), without its model printout on stdout."""
    import contextlib
    import io

    from rsl_rl.runners import OnPolicyRunner

    if cfg.ppo.init_std is None:  # the skill's exploration noise, resolved here so config.json records it
        cfg.ppo = replace(cfg.ppo, init_std=env.task.action_noise_std)
    if cfg.ppo.assist_init_support is None:
        cfg.ppo = replace(cfg.ppo, assist_init_support=env.task.assist_init_support)
    with contextlib.redirect_stdout(io.StringIO()):
        return OnPolicyRunner(env, rsl_config(cfg), log_dir=None, device="cpu")


def build_env(cfg: TrainConfig, robot: Robot | None = None) -> SpotterEnv:
    robot = robot or cfg.load_robot()
    assist = AssistConfig(**{**asdict(cfg.assist), "mode": cfg.curriculum.mode})
    task = make_task(cfg.skill, robot).with_weights(cfg.reward_weights)
    return SpotterEnv(robot, task, replace(cfg.env, seed=cfg.seed), assist=assist)


class StatsCollector:
    """Per-iteration statistics for the curriculum: assist usage, falls per group, tracking."""

    def __init__(self, env: SpotterEnv):
        self.env = env
        self.force_samples: list[np.ndarray] = []
        self.steps = {True: 0, False: 0}
        self.falls = {True: 0, False: 0}
        self.tracking = {True: [], False: []}  # per step, by group

    def add(self, extras: dict, assisted: np.ndarray) -> None:
        env = self.env
        if assisted.any():
            mag = np.linalg.norm(env.assist_force[assisted], axis=2) / env.robot.weight  # (n, 2)
            self.force_samples.append(mag)
        fallen = extras["fallen"]
        for group in (True, False):
            mask = assisted == group
            self.steps[group] += int(mask.sum())
            self.falls[group] += int((fallen & mask).sum())
        name = env.task.tracking_term
        term = env.last_terms.get(name)
        weight = env.reward_terms[name].weight if name in env.reward_terms else 0.0
        if term is not None and weight:
            for group in (True, False):
                mask = assisted == group
                if mask.any():
                    self.tracking[group].append(float(term[mask].mean() / (weight * env.dt)))

    def survival(self, group: bool) -> float | None:
        steps = self.steps[group]
        if steps == 0:
            return None
        episodes = steps * self.env.dt / self.env.task.episode_length_s  # episode-equivalents of time
        return max(0.0, 1.0 - self.falls[group] / episodes)

    def result(self, statistic: str) -> IterationStats:
        if self.force_samples:
            mags = np.concatenate(self.force_samples)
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


def _atomic_torch_save(obj: dict, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def _drop_rows_after(path: Path, iteration: int) -> int:
    """Remove the JSON lines of iterations after `iteration` (a run that died after its last checkpoint redoes
    them on resume, so they would appear twice); returns how many went."""
    if not path.is_file():
        return 0
    lines = path.read_text().splitlines()

    def keep(line: str) -> bool:
        try:
            return json.loads(line).get("iteration", 0) <= iteration
        except json.JSONDecodeError:  # a line cut short when the run died
            return False

    kept = [line for line in lines if line.strip() and keep(line)]
    if len(kept) < len(lines):
        atomic_write_text(path, "".join(line + "\n" for line in kept))
    return len(lines) - len(kept)


def _fmt_time(seconds: float) -> str:
    seconds = int(max(0, seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


class Trainer:
    def __init__(self, cfg: TrainConfig, run_dir: Path, resume: bool = False, quiet: bool = False):
        from torch.utils.tensorboard import SummaryWriter

        self.cfg, self.run_dir, self.quiet = cfg, Path(run_dir), quiet
        self.stop_requested = False  # set by `request_stop` (Ctrl-C, SIGTERM): stop after the current iteration
        torch.manual_seed(cfg.seed)
        torch.set_num_threads(1)  # the simulation's threads have the cores; small MLPs gain nothing from more
        np.random.seed(cfg.seed)
        self.robot = cfg.load_robot()
        self.env = build_env(cfg, self.robot)
        self.curriculum = Curriculum(cfg.curriculum)
        self.eval_command = cfg.eval_command or default_eval_command(cfg.skill, self.robot)
        self.ckpt_dir = self.run_dir / "checkpoints"
        self.ckpt_dir.mkdir(parents=True, exist_ok=True)
        self.runner = make_runner(self.env, cfg)
        if self.env.num_actions > self.env.num_joint_actions and not resume:
            self._init_assist_outputs()
        self.iteration = 0
        self.env_steps = 0
        self.wall_s = 0.0
        self.first_success: dict | None = None
        self.smoother = StatsSmoother()
        if resume:
            self._load(self.ckpt_dir / "latest.pt")
        else:
            (self.run_dir / "config.json").write_text(json.dumps(cfg.to_dict(), indent=2))
        self.writer = SummaryWriter(str(self.run_dir / "tb"))
        self._apply_curriculum()

    def _init_assist_outputs(self) -> None:
        policy, nj, p = self.runner.alg.get_policy(), self.env.num_joint_actions, self.cfg.ppo
        policy.distribution.std_param.data[nj:] = p.assist_init_std
        last = policy.mlp[-1]
        # tanh(bias) = share of the bound; with the PD prior the hold is the initial support and the correction is 0
        support = 0.0 if self.cfg.assist.prior == "pd" else p.assist_init_support
        share = min(support / self.cfg.assist.beta, 0.99)
        with torch.no_grad():
            last.bias[nj + 2] = float(np.arctanh(share))  # z of the left force
            last.bias[nj + 5] = float(np.arctanh(share))  # z of the right force

    # ----- checkpoints -----
    def save(self, tag: str | None = None) -> Path:
        data = self.runner.alg.save()
        data["iter"] = self.iteration
        data["infos"] = {
            "curriculum": self.curriculum.state_dict(),
            "env_steps": self.env_steps,
            "wall_s": self.wall_s,
            "train_config": self.cfg.to_dict(),
            "first_success": self.first_success,
            "rng": self.env.rng.bit_generator.state,
            "smoothed_stats": dict(self.smoother.values),
            "eval_command": list(self.eval_command),
            "robot": self.robot.name,
            "joint_names": self.robot.joint_names,
        }
        path = self.ckpt_dir / "latest.pt"
        _atomic_torch_save(data, path)
        if tag:
            _atomic_torch_save(data, self.ckpt_dir / f"model_{tag}.pt")
        return path

    def _load(self, path: Path) -> None:
        if not path.is_file():
            raise SpotterError(f"no checkpoint to resume at {path}")
        data = torch.load(path, weights_only=False, map_location="cpu")
        self.runner.alg.load(data, None, True)
        infos = data["infos"]
        self.iteration = int(data["iter"])
        for log in ("metrics.jsonl", "evals.jsonl"):
            _drop_rows_after(self.run_dir / log, self.iteration)
        self.curriculum.load_state_dict(infos["curriculum"])
        self.env_steps, self.wall_s = int(infos["env_steps"]), float(infos["wall_s"])
        self.first_success = infos.get("first_success")
        self.smoother.values = dict(infos.get("smoothed_stats", {}))
        self.env.rng.bit_generator.state = infos["rng"]

    # ----- the loop -----
    def _apply_curriculum(self) -> None:
        s = self.curriculum.s
        self.env.apply_curriculum(
            s.level, s.unassisted_share, s.penalty, self.curriculum.cfg.penalty_allowance, hold_share=s.hold_share
        )

    def _budget_done(self) -> bool:
        c = self.cfg
        return (
            (c.max_iterations is not None and self.iteration >= c.max_iterations)
            or (c.max_env_steps is not None and self.env_steps >= c.max_env_steps)
            or (c.max_wall_s is not None and self.wall_s >= c.max_wall_s)
        )

    def _progress_fraction(self) -> float:
        c, fractions = self.cfg, []
        if c.max_iterations:
            fractions.append(self.iteration / c.max_iterations)
        if c.max_env_steps:
            fractions.append(self.env_steps / c.max_env_steps)
        if c.max_wall_s:
            fractions.append(self.wall_s / c.max_wall_s)
        return max(fractions) if fractions else 0.0

    def train(self) -> dict:
        alg, env, cfg = self.runner.alg, self.env, self.cfg
        steps_per_iter = cfg.ppo.num_steps_per_env * env.num_envs
        obs = env.get_observations()
        alg.train_mode()
        metrics_file = open(self.run_dir / "metrics.jsonl", "a")
        try:
            while not self._budget_done() and not self.stop_requested:
                t0 = time.perf_counter()
                stats = StatsCollector(env)
                logs: dict[str, list[float]] = {}
                rewards_sum = 0.0
                with torch.inference_mode():
                    for _ in range(cfg.ppo.num_steps_per_env):
                        actions = alg.act(obs)
                        assisted = env.assistant.state.assisted & (env.assistant.state.level > 0)
                        obs, rewards, dones, extras = env.step(actions)
                        alg.process_env_step(obs, rewards, dones, extras)
                        stats.add(extras, assisted)
                        rewards_sum += float(rewards.mean())
                        for k, v in extras["log"].items():
                            logs.setdefault(k, []).append(v)
                    alg.compute_returns(obs)
                collect_s = time.perf_counter() - t0
                losses = alg.update()
                iter_s = time.perf_counter() - t0
                self.iteration += 1
                self.env_steps += steps_per_iter
                self.wall_s += iter_s
                it_stats = self.smoother.smooth(stats.result(cfg.curriculum.statistic))
                events = self.curriculum.update(it_stats)
                self._apply_curriculum()
                row = self._log_iteration(it_stats, logs, losses, rewards_sum, steps_per_iter, collect_s, iter_s)
                if cfg.eval_every and self.iteration % cfg.eval_every == 0:
                    row["eval"] = self.periodic_eval()
                metrics_file.write(json.dumps(row) + "\n")
                metrics_file.flush()
                for e in events:
                    self._print(f"curriculum: {e}")
                # every evaluated iteration keeps its checkpoint too, so the best evaluated policy can be picked
                # (`checkpoint.best_checkpoint`)
                evaluated = "eval" in row
                if evaluated or (cfg.checkpoint_every and self.iteration % cfg.checkpoint_every == 0):
                    self.save(tag=str(self.iteration))
        finally:
            metrics_file.close()
        self.save(tag=str(self.iteration))
        # a stopped run exits promptly: no final evaluation (`spotter eval` gives one, `--resume` continues)
        final = self.periodic_eval() if cfg.eval_every and not self.stop_requested else None
        self.save()
        self.writer.close()
        return {
            "stopped_early": self.stop_requested,
            "iterations": self.iteration,
            "env_steps": self.env_steps,
            "wall_s": self.wall_s,
            "stage": self.curriculum.stage,
            "switches": self.curriculum.s.switches,
            "first_success": self.first_success,
            "final_eval": final,
        }

    def request_stop(self) -> None:
        """Finish the current iteration, then checkpoint and return from `train` (safe from a signal handler)."""
        self.stop_requested = True

    def policy_fn(self):
        policy = self.runner.alg.get_policy()
        return lambda obs: policy(obs)

    def periodic_eval(self) -> dict:
        t0 = time.perf_counter()
        self.runner.alg.eval_mode()
        result = evaluate(
            self.policy_fn(),
            self.robot,
            self.env.task,
            self.eval_command,
            episodes=self.cfg.eval_episodes,
            duration_s=self.cfg.eval_duration_s,
            seed=10_000 + self.iteration,
        )
        self.runner.alg.train_mode()
        result["iteration"], result["env_steps"], result["wall_s"] = self.iteration, self.env_steps, self.wall_s
        result["eval_wall_s"] = time.perf_counter() - t0
        met = meets_target(result)
        result["meets_target"] = met
        if met and self.first_success is None:
            self.first_success = {"iteration": self.iteration, "env_steps": self.env_steps, "wall_s": self.wall_s}
        with open(self.run_dir / "evals.jsonl", "a") as f:
            f.write(json.dumps(result) + "\n")
        gait = ("foot_slip_m_per_s", "swing_clearance_m", "high_freq_share", "leg_torque_norm_nm")
        for key in ("fall_rate", "success_rate", "speed_mean", "steps_per_s", *gait):
            if result.get(key) is not None:
                self.writer.add_scalar(f"Eval/{key}", result[key], self.env_steps)
        self._print(
            f"eval (unassisted, {result['episodes']} x {result['duration_s']:.0f} s): "
            + summary_line(result)
            + ("  [meets target]" if met else "")
        )
        return result

    def _log_iteration(
        self,
        st: IterationStats,
        logs: dict,
        losses: dict,
        rewards_sum: float,
        steps_per_iter: int,
        collect_s: float,
        iter_s: float,
    ) -> dict:
        w, n = self.writer, self.env_steps
        cur = self.curriculum.s
        scalars = {
            "Curriculum/stage": cur.stage,
            "Curriculum/assist_left_over_mg": st.assist[0],
            "Curriculum/assist_right_over_mg": st.assist[1],
            "Curriculum/penalty_k_T": cur.penalty,
            "Curriculum/level": cur.level,
            "Curriculum/unassisted_share": cur.unassisted_share,
            "Curriculum/hold_share": cur.hold_share,
            "Curriculum/assisted_survival": st.assisted_survival,
            "Curriculum/tracking": st.tracking,
            "Perf/steps_per_s": steps_per_iter / iter_s,
            "Perf/collect_steps_per_s": steps_per_iter / collect_s,
            "Train/mean_step_reward": rewards_sum / self.cfg.ppo.num_steps_per_env,
        }
        if st.unassisted_survival is not None:
            scalars["Curriculum/unassisted_survival"] = st.unassisted_survival
        if st.unassisted_tracking is not None:
            scalars["Curriculum/unassisted_tracking"] = st.unassisted_tracking
        for k, values in logs.items():
            scalars[k] = float(np.mean(values))
        for k, v in losses.items():
            scalars[f"Loss/{k}"] = float(v)
        for k, v in scalars.items():
            w.add_scalar(k, v, n)
        done = self._progress_fraction()
        eta = self.wall_s * (1 - done) / done if done > 0 else float("nan")
        ep_len = scalars.get("Episode/length_s")
        ep_text = f"{ep_len:.1f} s" if ep_len is not None else "- (none ended)"
        self._print(
            f"it {self.iteration:5d} | stage {cur.stage} | assist {st.assist[0]:.2f}+{st.assist[1]:.2f} mg "
            f"(cap {cur.level:.2f}, unassisted {cur.unassisted_share:.0%}, k_T {cur.penalty:.2f}"
            + (f", held {cur.hold_share:.0%} of episodes" if cur.hold_share < 1.0 and cur.stage < 3 else "")
            + ") | "
            f"reward {scalars['Train/mean_step_reward']:.4f} | "
            f"ep {ep_text} | {steps_per_iter / iter_s:,.0f} steps/s | "
            f"{self.env_steps / 1e6:.2f} M | "
            f"{_fmt_time(self.wall_s)} | ETA {_fmt_time(eta) if eta == eta else '?'}"
        )
        return {"iteration": self.iteration, "env_steps": n, "wall_s": self.wall_s, **scalars}

    def _print(self, text: str) -> None:
        if not self.quiet:
            print(text, flush=True)


def meets_target(result: dict) -> bool:
    """The walk target: every walk criterion of the evaluation's means (`spotter.gait.walk_criteria`: falls in at
    most 10 % of episodes, speed within 25 % of the command, a natural step frequency, feet that do not slide,
    swings that clear the floor), for a forward command. Other skills: a success rate of at least 70 %."""
    if not str(result.get("skill", "")).startswith("walk"):
        return bool(result.get("success_rate", 0.0) >= 0.7)
    criteria = result.get("criteria") or {}
    return (
        bool(criteria) and all(criteria.values()) and result["fall_rate"] <= MAX_FALL_RATE and result["speed_cmd"] != 0
    )
