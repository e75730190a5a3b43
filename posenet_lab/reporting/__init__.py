"""Plots and reports of evaluations and sweeps of runs."""
