"""N simulations of one robot on MuJoCo Warp (`mujoco_warp`), with `BatchSim`'s interface and divergence guards.

`WarpSim` holds the arrays `BatchSim` holds (qpos, qvel, ctrl, xfrc_applied writable; sensordata,
actuator_force, site_xpos, xipos, time read) with the same meaning after each call, as torch tensors on Warp's
device: zero-copy views of Warp's own arrays (`wp.to_torch`), so a write is the simulation's state at its next
call and nothing is copied between host and device. `SpotterEnv` runs its array-API code on them
(`EnvConfig.backend = "warp"`, `spotter.sim.arrays`). Warp computes in float32: the tensors are float32, and
trajectories agree with `BatchSim`'s (float64) to about 1e-3 over a few control steps, not bit for bit
(tests/test_warp.py). The cuda path has not been run on a GPU yet.

Warp's cpu device runs kernels one world after another on one core: it exists for tests, not for speed. The
first use compiles Warp's kernels (tens of seconds per robot, cached under Warp's kernel cache afterwards).

Not supported here (each a one-line SpotterError): a model option that mujoco_warp rejects (put_model raises
NotImplementedError; the message names it), and everything that needs `BatchSim.batch` (per-simulation model
fields: domain randomisation, `spotter bench --robust`; `get_data` for rendering a gym env).
"""

from __future__ import annotations

import os

import mujoco
import numpy as np
import torch

from spotter.errors import SpotterError
from spotter.robots import Robot
from spotter.robots.robot import HOME_KEY

INSTALL_HINT = "the warp backend needs mujoco-warp: pip install 'spotter[gpu]'"
# MjData fields that make up a simulation's state (BatchSim's mjSTATE_INTEGRATION row, less what these robots
# never have: history, eq_active, mocap, userdata, plugins). A reset copies the home values of all of them.
STATE_FIELDS = ("time", "qpos", "qvel", "act", "qacc_warmstart", "ctrl", "qfrc_applied", "xfrc_applied")
OUTPUT_FIELDS = ("sensordata", "actuator_force", "site_xpos", "xipos", "qacc")
MAX_VALUE = 1e10  # mjMAXVAL: beyond it MuJoCo's step checks count a simulation as diverged (and reset it)


def import_warp():
    """(warp, mujoco_warp), or a SpotterError saying how to install them."""
    try:
        import mujoco_warp
        import warp
    except ImportError as err:
        raise SpotterError(INSTALL_HINT) from err
    if warp.config.log_level == warp.LOG_INFO:  # Warp's default prints a line per kernel module loaded
        warp.config.log_level = warp.LOG_WARNING
    warp.config.quiet = True  # no banner on stdout: `spotter bench --json` prints JSON alone
    return warp, mujoco_warp


def require_supported(env_cfg) -> None:
    """A one-line SpotterError for environment settings the warp backend does not run yet."""
    if env_cfg.robustness.randomization.enabled:
        raise SpotterError(
            "the warp backend does not run domain randomisation yet (env.robustness.randomization: per-simulation"
            " model fields are mujoco.batch's); use env.backend=mujoco or switch randomization off"
        )


def default_device() -> str:
    """Warp's cuda device when one is present and torch can use it too (the environment's tensors), else its cpu
    device."""
    import torch

    wp, _ = import_warp()
    return "cuda" if wp.get_cuda_device_count() > 0 and torch.cuda.is_available() else "cpu"


class WarpSim:
    """BatchSim on mujoco_warp: its arrays (as torch tensors) and calls (reset_home, forward, step -> diverged
    mask).

    nconmax and njmax are contacts and constraint rows per world; a world that fills its constraint rows, or a
    step whose contacts overflow the shared contact buffer, counts as diverged (its physics dropped rows)."""

    def __init__(
        self,
        robot: Robot,
        num_envs: int,
        device: str = "auto",
        model: mujoco.MjModel | None = None,
        nconmax: int = 64,
        njmax: int = 192,
    ):
        wp, mjw = import_warp()
        self._wp, self._mjw = wp, mjw
        self.robot = robot
        self.model = model if model is not None else robot.model
        self.num_envs = num_envs
        if device == "auto":
            device = default_device()
        if device == "cuda" and wp.get_cuda_device_count() == 0:
            raise SpotterError("--device cuda: Warp finds no CUDA device here; use --device cpu")
        if device == "cuda" and not torch.cuda.is_available():
            raise SpotterError(
                "--device cuda: this PyTorch has no CUDA (a CPU build); install a CUDA build of torch, or --device cpu"
            )
        if device not in ("cpu", "cuda"):
            raise SpotterError(f"warp device must be cpu, cuda or auto, got {device!r}")
        if device == "cuda" and "LOCAL_RANK" in os.environ:  # torchrun: each process on its own GPU
            device = f"cuda:{int(os.environ['LOCAL_RANK']) % wp.get_cuda_device_count()}"
        self.device = device
        # the tensors' device: cpu, or Warp's cuda device by its index (cuda:k), current for torch too, so that
        # nothing of this process lands on another GPU
        self.torch_device = torch.device(str(wp.get_device(device)))
        if self.torch_device.type == "cuda":
            torch.cuda.set_device(self.torch_device)
        m = self.model
        home = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, home, HOME_KEY)
        mujoco.mj_forward(m, home)
        with wp.ScopedDevice(device):
            try:
                self.wmodel = mjw.put_model(m)
            except NotImplementedError as err:
                raise SpotterError(f"the warp backend does not support this model of {robot.name}: {err}") from err
            self.wdata = mjw.put_data(m, home, nworld=num_envs, nconmax=nconmax, njmax=njmax)
        self.njmax = njmax
        # the acceleration-stage sensors (contact forces): after a step they keep the last substep's values,
        # as BatchSim's step(stage=mjSTAGE_VEL) leaves them; the final position/velocity pass would zero them
        needstage = m.sensor_needstage
        acc_cols = np.concatenate(
            [
                np.arange(m.sensor_adr[i], m.sensor_adr[i] + m.sensor_dim[i])
                for i in range(m.nsensor)
                if needstage[i] == mujoco.mjtStage.mjSTAGE_ACC
            ]
            or [np.zeros(0, dtype=int)]
        ).astype(int)
        self._acc_sensor_cols = torch.as_tensor(acc_cols, dtype=torch.int64, device=self.torch_device)
        self._arrays: dict[str, torch.Tensor] = {}
        for name in STATE_FIELDS + OUTPUT_FIELDS:
            warr = getattr(self.wdata, name)
            empty = torch.zeros((num_envs, 0), dtype=torch.float32, device=self.torch_device)
            self._arrays[name] = wp.to_torch(warr) if warr.size > 0 else empty  # a view of Warp's memory
        self._nefc, self._nacon = wp.to_torch(self.wdata.nefc), wp.to_torch(self.wdata.nacon)
        a = self._arrays
        self.qpos, self.qvel, self.ctrl, self.xfrc_applied = a["qpos"], a["qvel"], a["ctrl"], a["xfrc_applied"]
        self.sensordata, self.actuator_force = a["sensordata"], a["actuator_force"]
        self.site_xpos, self.xipos = a["site_xpos"], a["xipos"]  # for forces applied at points; body CoMs
        self.time = a["time"]  # (N,) simulated time since each simulation's reset [s]
        # a reset is a copy of these rows: the home keyframe, time 0, no forces, no warm start
        self.home_state = {name: a[name][0].clone() for name in STATE_FIELDS}
        self._graph = None
        self.reset_home()
        self.forward()

    def _before_warp(self) -> None:
        """Warp runs on its own stream: torch's writes to the shared memory must be done first."""
        if self.torch_device.type == "cuda":
            torch.cuda.current_stream(self.torch_device).synchronize()

    def get_state(self) -> dict[str, torch.Tensor]:
        """A copy of every simulation's state rows (for `spotter bench`'s replay)."""
        return {name: self._arrays[name].clone() for name in STATE_FIELDS}

    def set_state(self, state: dict[str, torch.Tensor]) -> None:
        for name, rows in state.items():
            self._arrays[name][...] = torch.as_tensor(rows, device=self.torch_device)

    def reset_home(self, ids: torch.Tensor | np.ndarray | None = None) -> None:
        """Reset the given simulations to the robot's home keyframe (soles on the floor, time 0, no forces)."""
        sel = slice(None) if ids is None else torch.as_tensor(ids, device=self.torch_device)
        for name, row in self.home_state.items():
            self._arrays[name][sel] = row

    def forward(self, ids: torch.Tensor | np.ndarray | None = None) -> None:
        """Refresh position- and velocity-dependent outputs (sensors) after writing the state. Warp runs every
        world; the others' outputs are recomputed from their unchanged state (the same values, their
        acceleration-stage sensors kept)."""
        if ids is not None and not len(ids):
            return
        cols = self._acc_sensor_cols
        acc = self.sensordata[:, cols].clone()
        self._before_warp()
        with self._wp.ScopedDevice(self.device):
            self._mjw.step1(self.wmodel, self.wdata)
        self._wp.synchronize_device(self.device)
        reset = torch.zeros(self.num_envs, dtype=torch.bool, device=self.torch_device)
        reset[slice(None) if ids is None else torch.as_tensor(ids, device=self.torch_device)] = True
        self.sensordata[:, cols] = torch.where(reset[:, None], 0.0, acc)  # a reset world has no contact forces yet

    def _substeps(self, substeps: int) -> None:
        mjw = self._mjw
        for _ in range(substeps):
            mjw.step(self.wmodel, self.wdata)
        self._acc_snapshot.assign(self.wdata.sensordata)
        mjw.step1(self.wmodel, self.wdata)  # position and velocity outputs at the new state, as BatchSim's

    def step(self, substeps: int) -> torch.Tensor:
        """Advance every simulation; return a bool mask of the ones that diverged (state or accelerations not
        finite or beyond mjMAXVAL, or constraint rows overflowed). Diverged simulations are put back at home, as
        MuJoCo resets a diverged simulation (BatchSim: to the model defaults); the env resets them anyway."""
        wp = self._wp
        self._before_warp()
        if not hasattr(self, "_acc_snapshot"):
            self._acc_snapshot = wp.zeros_like(self.wdata.sensordata)
        if self.device.startswith("cuda"):  # one CUDA graph per substep count: the launches replayed, not re-issued
            if self._graph is None or self._graph[0] != substeps:
                with wp.ScopedDevice(self.device), wp.ScopedCapture() as capture:
                    self._substeps(substeps)
                self._graph = (substeps, capture.graph)
            wp.capture_launch(self._graph[1])
        else:
            with wp.ScopedDevice(self.device):
                self._substeps(substeps)
        wp.synchronize_device(self.device)
        cols = self._acc_sensor_cols
        if len(cols):
            self.sensordata[:, cols] = wp.to_torch(self._acc_snapshot)[:, cols]
        failed = torch.zeros(self.num_envs, dtype=torch.bool, device=self.torch_device)
        for x in (self.qpos, self.qvel, self._arrays["qacc"]):
            failed |= ~(x.abs() <= MAX_VALUE).all(dim=1)  # NaN compares False
        failed |= self._nefc >= self.njmax
        failed |= self._nacon[0] > self.wdata.naconmax  # the shared contact buffer overflowed: every world
        ids = torch.nonzero(failed).flatten()  # a read-back: the count of diverged worlds
        if len(ids):
            self.reset_home(ids)
            self.forward(ids)
        return failed
