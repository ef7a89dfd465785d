"""N simulations of one robot on MuJoCo Warp (`mujoco_warp`), with `BatchSim`'s interface and divergence guards.

`WarpSim` holds the same arrays as `BatchSim` (qpos, qvel, ctrl, xfrc_applied writable; sensordata,
actuator_force, site_xpos, xipos, time read) with the same meaning after each call, so `SpotterEnv` runs on it
unchanged (`EnvConfig.backend = "warp"`). Warp computes in float32: the arrays are float32, and trajectories
agree with `BatchSim`'s (float64) to about 1e-3 over a few control steps, not bit for bit (tests/test_warp.py).

Devices. On Warp's "cpu" device the arrays are NumPy views of Warp's own arrays (zero-copy): a write is the
simulation's state at its next call. On "cuda" they are host copies: every call uploads the state arrays before
it runs and downloads state and outputs after. That is the slow path, kept only until the environment runs on
torch arrays on the GPU (issue 26's second part); it is not a measure of what Warp does on a GPU. The cuda path
has not been run on a GPU yet.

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
    """Warp's cuda device when one is present, else its cpu device."""
    wp, _ = import_warp()
    return "cuda" if wp.get_cuda_device_count() > 0 else "cpu"


class WarpSim:
    """BatchSim on mujoco_warp: the same arrays and calls (reset_home, forward, step -> diverged mask).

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
        if device not in ("cpu", "cuda"):
            raise SpotterError(f"warp device must be cpu, cuda or auto, got {device!r}")
        if device == "cuda" and "LOCAL_RANK" in os.environ:  # torchrun: each process on its own GPU
            device = f"cuda:{int(os.environ['LOCAL_RANK']) % wp.get_cuda_device_count()}"
        self.device = device
        self.on_host = device == "cpu"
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
        self._acc_sensor_cols = np.concatenate(
            [
                np.arange(m.sensor_adr[i], m.sensor_adr[i] + m.sensor_dim[i])
                for i in range(m.nsensor)
                if needstage[i] == mujoco.mjtStage.mjSTAGE_ACC
            ]
            or [np.zeros(0, dtype=int)]
        ).astype(int)
        self._fields = [f for f in STATE_FIELDS + OUTPUT_FIELDS if getattr(self.wdata, f).size > 0]
        self._arrays: dict[str, np.ndarray] = {}
        for name in STATE_FIELDS + OUTPUT_FIELDS:
            warr = getattr(self.wdata, name)
            # cpu: a view of Warp's memory; cuda: a host copy synchronised by every call
            self._arrays[name] = warr.numpy() if warr.size > 0 else np.zeros((num_envs, 0), dtype=np.float32)
        a = self._arrays
        self.qpos, self.qvel, self.ctrl, self.xfrc_applied = a["qpos"], a["qvel"], a["ctrl"], a["xfrc_applied"]
        self.sensordata, self.actuator_force = a["sensordata"], a["actuator_force"]
        self.site_xpos, self.xipos = a["site_xpos"], a["xipos"]  # for forces applied at points; body CoMs
        self.time = a["time"]  # (N,) simulated time since each simulation's reset [s]
        # a reset is a copy of these rows: the home keyframe, time 0, no forces, no warm start
        self.home_state = {name: a[name][0].copy() for name in STATE_FIELDS}
        self._graph = None
        self.reset_home()
        self.forward()

    # ----- host <-> device (no-ops on the cpu device, whose arrays are views) -----
    def _upload(self) -> None:
        if not self.on_host:
            for name in STATE_FIELDS:
                if getattr(self.wdata, name).size > 0:
                    getattr(self.wdata, name).assign(self._arrays[name])

    def _download(self) -> None:
        if not self.on_host:
            for name in self._fields:
                self._arrays[name][...] = getattr(self.wdata, name).numpy()

    def get_state(self) -> dict[str, np.ndarray]:
        """A copy of every simulation's state rows (for `spotter bench`'s replay)."""
        return {name: self._arrays[name].copy() for name in STATE_FIELDS}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        for name, rows in state.items():
            self._arrays[name][...] = rows

    def reset_home(self, ids: np.ndarray | None = None) -> None:
        """Reset the given simulations to the robot's home keyframe (soles on the floor, time 0, no forces)."""
        sel = slice(None) if ids is None else ids
        for name, row in self.home_state.items():
            self._arrays[name][sel] = row

    def forward(self, ids: np.ndarray | None = None) -> None:
        """Refresh position- and velocity-dependent outputs (sensors) after writing the state. Warp runs every
        world; the others' outputs are recomputed from their unchanged state (the same values, their
        acceleration-stage sensors kept)."""
        if ids is not None and not len(ids):
            return
        self._upload()
        acc = self.sensordata[:, self._acc_sensor_cols].copy()
        with self._wp.ScopedDevice(self.device):
            self._mjw.step1(self.wmodel, self.wdata)
        self._wp.synchronize_device(self.device)
        self._download()
        reset = np.zeros(self.num_envs, dtype=bool)
        reset[slice(None) if ids is None else ids] = True
        cols = self._acc_sensor_cols
        self.sensordata[np.ix_(~reset, cols)] = acc[~reset]
        self.sensordata[np.ix_(reset, cols)] = 0.0  # a reset world has no contact forces yet

    def _substeps(self, substeps: int) -> None:
        mjw = self._mjw
        for _ in range(substeps):
            mjw.step(self.wmodel, self.wdata)
        self._acc_snapshot.assign(self.wdata.sensordata)
        mjw.step1(self.wmodel, self.wdata)  # position and velocity outputs at the new state, as BatchSim's

    def step(self, substeps: int) -> np.ndarray:
        """Advance every simulation; return a bool mask of the ones that diverged (state or accelerations not
        finite or beyond mjMAXVAL, or constraint rows overflowed). Diverged simulations are put back at home, as
        MuJoCo resets a diverged simulation (BatchSim: to the model defaults); the env resets them anyway."""
        wp = self._wp
        self._upload()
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
        self._download()
        cols = self._acc_sensor_cols
        if len(cols):
            self.sensordata[:, cols] = self._acc_snapshot.numpy()[:, cols]
        failed = np.zeros(self.num_envs, dtype=bool)
        for x in (self.qpos, self.qvel, self._arrays["qacc"]):
            failed |= ~(np.abs(x) <= MAX_VALUE).all(axis=1)  # NaN compares False
        failed |= self.wdata.nefc.numpy() >= self.njmax
        if int(self.wdata.nacon.numpy()[0]) > self.wdata.naconmax:
            failed[:] = True
        if failed.any():
            ids = np.flatnonzero(failed)
            self.reset_home(ids)
            self.forward(ids)
        return failed
