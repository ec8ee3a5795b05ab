"""Compute the model fast: C kernels generated from the symbolic model, compiled and cached
on disk, the CompiledModel that calls them, and the force-expression and regressor modules
built the same way."""
