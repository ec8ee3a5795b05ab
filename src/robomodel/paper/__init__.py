"""The seed paper: its printed numbers and equations, and the study (``robomodel run``) that
sets them beside the correct derivation, the simulation and the analytic method."""
