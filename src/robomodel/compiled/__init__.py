"""Compute the model fast: C kernels generated from the symbolic model, compiled and cached
on disk, the CompiledModel that calls them, the lambdify fallback, force modules, and the
independent numeric Newton–Euler used as a cross-check."""
