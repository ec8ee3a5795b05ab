"""Derive the model symbolically: transition matrices and frames, Lagrange's equations by
the trace formula, the O(n) Newton–Euler and articulated-body passes, exact reductions and
the printers."""
