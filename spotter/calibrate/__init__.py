"""Simulation calibration from recorded joint logs (the seed's eq. 10):
theta* = argmin_theta sum_t |q_sim(t; theta) - q_real(t)|, over physical parameters of the simulator.

- `joint_log`: read and check a log (CSV or NPZ, the format `spotter baseline walk --log` writes);
- `parameters`: the calibratable parameters, their ranges, and the parameter file training reads;
- `rollout`: one candidate: the same controller with the same commands (closed loop), or the logged joint
  targets replayed open loop, in a simulator with the candidate's parameters; its loss;
- `search`: random, grid and CMA-ES (the `cma` package) over the ranges, candidates in parallel processes.
"""
