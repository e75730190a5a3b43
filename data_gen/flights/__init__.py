"""Simulated flights over a textured floor (``python -m data_gen.simulate``): a quadrotor-consistent trajectory, its
IMU, range finder and ground truth, frames rendered with exposure blur, written as EuRoC or UZH-FPV folders that
:func:`posenet_lab.sequences.open_sequence` reads back.

Modules: :mod:`.trajectory` (position terms, attitude from the thrust direction, body rates), :mod:`.sensors`
(IMU with Kalibr-style noise, range finder), :mod:`.camera` (mounts, the floor, pinhole and fisheye rendering),
:mod:`.writers` (EuRoC and UZH-FPV layouts), :mod:`.settings` (validation before any work), :mod:`.simulator`
(a flight without its files: sensors, render poses, the floor's renderer) and :mod:`.quadrotor` (the vehicle and
the position controller the closed loop flies).
"""
