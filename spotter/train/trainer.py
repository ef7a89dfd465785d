"""Training: rsl-rl-lib's PPO on the batched environment, with the assistive force curriculum around it.

The loop is rsl-rl's OnPolicyRunner loop (act, step, process_env_step, compute_returns, update) with what a
curriculum needs between iterations: statistics for the stage logic, a periodic *unassisted* evaluation with
the skill's success criteria, budgets by iterations, env steps or wall time, atomic checkpoints that carry
the curriculum state, TensorBoard scalars and a progress line.

Run folder:  config.toml (the resolved tree)  metrics.jsonl (one line per iteration)  evals.jsonl
             checkpoints/{latest,model_N}.pt  hosts.jsonl (the machine and commit of each start and resume)
             tb/ (TensorBoard)  plots/ (spotter plot)
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from spotter.assist.curriculum import Curriculum, IterationStats
from spotter.config.run import CONFIG_FILE, RunConfig
from spotter.errors import SpotterError
from spotter.evaluate import evaluate, summary_line
from spotter.files import atomic_torch_save, atomic_write_text, drop_rows_after
from spotter.host import device_name, host_info
from spotter.robots import Robot
from spotter.sim.env import SpotterEnv
from spotter.skills import skill_named
from spotter.train.distributed import Processes
from spotter.train.lipschitz import GradientPenalty
from spotter.train.ppo import make_ppo
from spotter.train.signals import stop_on_signals
from spotter.train.stats import StatsCollector, StatsSmoother

HOSTS_FILE = "hosts.jsonl"


def build_env(cfg: RunConfig, robot: Robot | None = None, rank: int = 0, training: bool = False) -> SpotterEnv:
    """The run's environments; process `rank` of a data-parallel run seeds its own (1000 apart). `training`: the
    learner's, without the heading hold (`TaskConfig.for_learning`)."""
    robot = robot or cfg.load_robot()
    task = cfg.skill.for_learning() if training else cfg.skill
    return SpotterEnv(robot, task, replace(cfg.env, seed=cfg.seed + 1000 * rank), assist=cfg.assist)


def _fmt_time(seconds: float) -> str:
    seconds = int(max(0, seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


class Trainer:
    def __init__(self, cfg: RunConfig, run_dir: Path, resume: bool = False, quiet: bool = False):
        from torch.utils.tensorboard import SummaryWriter

        self.procs = Processes.from_env()  # one process, or torchrun's data-parallel group
        self.procs.start()
        self.cfg, self.run_dir, self.quiet = cfg, Path(run_dir), quiet or not self.procs.is_main
        self.stop_requested = False  # set by `request_stop` (Ctrl-C, SIGTERM): stop after the current iteration
        torch.manual_seed(cfg.seed + self.procs.rank)  # each process its own action noise (networks: broadcast)
        torch.set_num_threads(1)  # the simulation's threads have the cores; small MLPs gain nothing from more
        np.random.seed(cfg.seed)
        self.robot = cfg.load_robot()
        self.env = build_env(cfg, self.robot, self.procs.rank, training=True)
        if cfg.ppo.symmetry:  # before the run folder exists: a robot or skill without a mirror writes nothing
            try:
                self.env.mirror()
            except ValueError as err:
                raise SpotterError(f"ppo.symmetry: {err} (--set ppo.symmetry=false trains without it)") from None
        self.curriculum = Curriculum(cfg.curriculum, cfg.assist.mode)
        self.eval_command = cfg.eval.command or skill_named(cfg.skill.name).default_eval_command(cfg.skill)
        self.ckpt_dir = self.run_dir / "checkpoints"
        self.ckpt_dir.mkdir(parents=True, exist_ok=True)
        self.alg = make_ppo(self.env, cfg.ppo, self.procs.ppo_config(), device=self.env.device)
        if self.env.num_actions > self.env.num_joint_actions and not resume:
            self._init_assist_outputs()
        self.lipschitz = (
            GradientPenalty(self.alg, cfg.ppo.lipschitz_coef, self.env.num_joint_actions)
            if cfg.ppo.lipschitz_coef > 0
            else None
        )
        self.iteration = 0
        self.env_steps = 0
        self.wall_s = 0.0
        self.first_success: dict | None = None
        self.last_eval: dict | None = None  # the latest periodic evaluation (a stopped run reports it)
        self.smoother = StatsSmoother()
        if resume:
            self._load(self.ckpt_dir / "latest.pt")
        elif self.procs.is_main:
            atomic_write_text(self.run_dir / CONFIG_FILE, cfg.to_toml())
        if self.procs.is_main:  # runs part between kinds of CPU (`spotter.host`): each start says where it ran
            with open(self.run_dir / HOSTS_FILE, "a") as f:
                f.write(json.dumps(self._start_record() | host_info()) + "\n")
        if self.procs.distributed:
            self.alg.broadcast_parameters()  # every process starts from process 0's networks
        self.writer = SummaryWriter(str(self.run_dir / "tb")) if self.procs.is_main else None
        self._apply_curriculum()

    def _start_record(self) -> dict:
        return {
            "from_iteration": self.iteration,
            "processes": self.procs.world_size,
            "physics": f"{self.cfg.env.backend} on {device_name(self.env.device)}",
            "threads": self.cfg.env.nthread,
        }

    def _init_assist_outputs(self) -> None:
        policy, nj, p = self.alg.get_policy(), self.env.num_joint_actions, self.cfg.ppo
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
        if not self.procs.is_main:  # process 0 writes the run folder
            return self.ckpt_dir / "latest.pt"
        data = self.alg.save()
        data["iter"] = self.iteration
        data["infos"] = {
            "curriculum": self.curriculum.state_dict(),
            "env_steps": self.env_steps,
            "wall_s": self.wall_s,
            "run_config": self.cfg.to_dict(),
            "first_success": self.first_success,
            "rng": self.env.rng.state_dict(),
            "smoothed_stats": dict(self.smoother.values),
            "eval_command": list(self.eval_command),
            "robot": self.robot.name,
            "joint_names": self.robot.joint_names,
        }
        path = self.ckpt_dir / "latest.pt"
        atomic_torch_save(data, path)
        if tag:
            atomic_torch_save(data, self.ckpt_dir / f"model_{tag}.pt")
        return path

    def _load(self, path: Path) -> None:
        if not path.is_file():
            raise SpotterError(f"no checkpoint to resume at {path}")
        data = torch.load(path, weights_only=False, map_location="cpu")
        self.alg.load(data, None, True)
        infos = data["infos"]
        self.iteration = int(data["iter"])
        if self.procs.is_main:  # process 0 owns the logs
            for log in ("metrics.jsonl", "evals.jsonl"):
                drop_rows_after(self.run_dir / log, self.iteration)
        self.procs.agree(True)  # the others wait until they are trimmed
        self.curriculum.load_state_dict(infos["curriculum"])
        self.env_steps, self.wall_s = int(infos["env_steps"]), float(infos["wall_s"])
        self.first_success = infos.get("first_success")
        self.smoother.values = dict(infos.get("smoothed_stats", {}))
        if self.procs.is_main:  # the other processes keep their own environments' seeds
            self.env.rng.load_state_dict(infos["rng"])

    # ----- the loop -----
    def _apply_curriculum(self) -> None:
        s = self.curriculum.s
        self.env.apply_curriculum(s.level, s.unassisted_share, s.penalty, self.curriculum.cfg.penalty_allowance)

    def _budget_done(self) -> bool:
        b = self.cfg.budget
        return (
            (b.iterations is not None and self.iteration >= b.iterations)
            or (b.env_steps is not None and self.env_steps >= b.env_steps)
            or (b.minutes is not None and self.wall_s >= b.minutes * 60.0)
        )

    def _progress_fraction(self) -> float:
        b, fractions = self.cfg.budget, []
        if b.iterations:
            fractions.append(self.iteration / b.iterations)
        if b.env_steps:
            fractions.append(self.env_steps / b.env_steps)
        if b.minutes:
            fractions.append(self.wall_s / (b.minutes * 60.0))
        return max(fractions) if fractions else 0.0

    def train(self) -> dict:
        alg, env, cfg = self.alg, self.env, self.cfg
        steps_per_iter = cfg.ppo.num_steps_per_env * env.num_envs * self.procs.world_size  # samples, all processes
        obs = env.get_observations()
        alg.train_mode()
        metrics_file = open(self.run_dir / "metrics.jsonl", "a") if self.procs.is_main else None
        try:
            while not self.procs.agree(self._budget_done() or self.stop_requested):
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
                        rewards_sum += rewards.mean().double()  # summed where the rewards are: no read-back
                        for k, v in extras["log"].items():
                            logs.setdefault(k, []).append(v)
                    alg.compute_returns(obs)
                collect_s = time.perf_counter() - t0
                losses = alg.update()
                if self.lipschitz is not None:
                    losses["lipschitz"] = self.lipschitz.pop_mean()
                iter_s = time.perf_counter() - t0
                self.iteration += 1
                self.env_steps += steps_per_iter
                self.wall_s += iter_s
                it_stats = self.smoother.smooth(self.procs.mean_stats(stats.result(cfg.curriculum.statistic)))
                events = self.curriculum.update(it_stats)
                self._apply_curriculum()
                if not self.procs.is_main:  # process 0 logs, evaluates and checkpoints
                    continue
                row = self._log_iteration(it_stats, logs, losses, float(rewards_sum), steps_per_iter, collect_s, iter_s)
                if cfg.eval.every and self.iteration % cfg.eval.every == 0:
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
            if metrics_file is not None:
                metrics_file.close()
        self.stop_requested = self.procs.agree(self.stop_requested)
        self.save(tag=str(self.iteration))
        # a stopped run exits promptly: no final evaluation (`spotter eval` gives one, `--resume` continues)
        evaluate_now = cfg.eval.every and not self.stop_requested and self.procs.is_main
        final = self.periodic_eval() if evaluate_now else None
        self.save()
        if self.writer is not None:
            self.writer.close()
        self.procs.finish()
        return {
            "stopped_early": self.stop_requested,
            "skill": cfg.skill.name,
            "iterations": self.iteration,
            "env_steps": self.env_steps,
            "wall_s": self.wall_s,
            "stage": self.curriculum.stage,
            "switches": self.curriculum.s.switches,
            "first_success": self.first_success,
            "final_eval": final,
            "last_eval": self.last_eval,  # the final one, or a stopped run's last periodic one
        }

    def request_stop(self) -> None:
        """Finish the current iteration, then checkpoint and return from `train` (safe from a signal handler)."""
        self.stop_requested = True

    def policy_fn(self):
        """The policy for evaluations, which run on the MuJoCo backend's CPU arrays whatever the learner's device."""
        policy, device = self.alg.get_policy(), self.env.device
        return lambda obs: policy(obs.to(device)).cpu()

    def periodic_eval(self) -> dict:
        t0 = time.perf_counter()
        self.alg.eval_mode()
        result = evaluate(
            self.policy_fn(),
            self.robot,
            self.cfg.skill,
            self.eval_command,
            episodes=self.cfg.eval.episodes,
            duration_s=self.cfg.eval.duration_s,
            seed=10_000 + self.iteration,
        )
        self.alg.train_mode()
        result["iteration"], result["env_steps"], result["wall_s"] = self.iteration, self.env_steps, self.wall_s
        result["eval_wall_s"] = time.perf_counter() - t0
        self.last_eval = result
        met = skill_named(result["skill"]).meets_target(result)
        result["meets_target"] = met
        if met and self.first_success is None:
            self.first_success = {"iteration": self.iteration, "env_steps": self.env_steps, "wall_s": self.wall_s}
        with open(self.run_dir / "evals.jsonl", "a") as f:
            f.write(json.dumps(result) + "\n")
        gait = (
            "foot_slip_m_per_s",
            "swing_clearance_m",
            "high_freq_share",
            "leg_torque_norm_nm",
            "leg_torque_saturated_share",
        )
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
            f"(cap {cur.level:.2f}, unassisted {cur.unassisted_share:.0%}, k_T {cur.penalty:.2f}" + ") | "
            f"reward {scalars['Train/mean_step_reward']:.4f} | "
            f"ep {ep_text} | {steps_per_iter / iter_s:,.0f} steps/s | "
            f"{self.env_steps / 1e6:.2f} M | "
            f"{_fmt_time(self.wall_s)} | ETA {_fmt_time(eta) if eta == eta else '?'}"
        )
        return {"iteration": self.iteration, "env_steps": n, "wall_s": self.wall_s, **scalars}

    def _print(self, text: str) -> None:
        if not self.quiet:
            print(text, flush=True)


def run_trainer(trainer: Trainer) -> dict:
    """Train to the budget (Ctrl-C or SIGTERM: stop after the iteration, checkpointed) and write summary.json."""
    with stop_on_signals(trainer):
        summary = trainer.train()
    if trainer.procs.is_main:
        atomic_write_text(trainer.run_dir / "summary.json", json.dumps(summary, indent=2, default=str))
    return summary
