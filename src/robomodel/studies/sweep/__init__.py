"""Parameter studies at scale: one compiled model for a whole sweep, its points in batches,
on this machine's cores or a Dask cluster.

* :mod:`~robomodel.studies.sweep.sampling` — :class:`ParameterRange`, grid, Latin-hypercube
  and random points;
* :mod:`~robomodel.studies.sweep.spec` — :class:`SweepSpec` (what each point computes, its
  metrics) and the table of inputs;
* :mod:`~robomodel.studies.sweep.points` — one chunk of points computed (a worker's task);
* :mod:`~robomodel.studies.sweep.execution` — where the chunks run (Dask local or
  distributed);
* :mod:`~robomodel.studies.sweep.run` — a sweep run resumably into a results folder's chunk
  store (its key, what the folder holds already, the chunks still to compute);
* :mod:`~robomodel.studies.sweep.sizing` — what the points say of the drives (the largest
  forces and where, per payload).

:func:`model_and_inputs` builds the model and the inputs; the results folder and the report
are written by :func:`robomodel.reports.sweep_report.write_sweep` (what ``robomodel sweep``
does).

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> spec = SweepSpec(load_robot("mp5"), (ParameterRange.parse("m5=10:30:3"),),
...                  forces=("0", "0", "800", "0", "0"), t_end=0.5, samples=11)
>>> model, table = model_and_inputs(spec)
>>> result = evaluate_chunk(spec, table)
>>> [f"{z:.3f}" for z in result["q3_final"]]  # where the lift is after 0.5 s, m
['0.440', '0.202', '0.024']
"""

from __future__ import annotations

import numpy as np

from robomodel.compiled.model import CompiledModel
from robomodel.studies.inverse_kinematics import workspace
from robomodel.studies.sweep.execution import chunk_size, failed_chunk, run_chunks
from robomodel.studies.sweep.points import evaluate_chunk, sweep_model
from robomodel.studies.sweep.sampling import METHODS, ParameterRange, SweepError, sample_points
from robomodel.studies.sweep.sizing import OK
from robomodel.studies.sweep.spec import (
    METRICS,
    SweepSpec,
    chunks,
    inputs_table,
    metric_columns,
    targets_of,
)

__all__ = [
    "METHODS",
    "METRICS",
    "OK",
    "ParameterRange",
    "SweepError",
    "SweepSpec",
    "chunk_size",
    "chunks",
    "evaluate_chunk",
    "failed_chunk",
    "inputs_table",
    "metric_columns",
    "model_and_inputs",
    "run_chunks",
    "sample_points",
    "sweep_model",
]


def model_and_inputs(
    spec: SweepSpec, *, progress: bool | None = None
) -> tuple[CompiledModel, dict[str, np.ndarray]]:
    """The sweep's compiled model (built or loaded once; ``progress`` as in
    :func:`robomodel.compiled.model.compile_model`) and every point's inputs.

    Workspace targets are tool points of random configurations within the joint limits,
    at the robot file's values of the parameters (``spec.seed``).
    """
    model = sweep_model(spec, progress=progress)
    drawn = None
    if spec.mode == "reach" and spec.workspace_targets:
        drawn = workspace(model, samples=spec.workspace_targets, seed=spec.seed)
    return model, inputs_table(spec, targets_of(spec, drawn))
