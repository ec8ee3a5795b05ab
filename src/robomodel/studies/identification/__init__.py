"""Identification of a robot's parameters from measured motion: excitation trajectories
(excitation.py), estimation (estimation.py)."""
