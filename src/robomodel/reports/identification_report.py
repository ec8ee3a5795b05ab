"""The files of ``robomodel identify``: an
:class:`~robomodel.studies.identification.estimation.Identification` as a results folder.

- ``identified.json``: the base parameters (names, expressions in the file's parameters,
  estimates, standard deviations, relative deviations in %), the condition number of the
  base regressor, the residual RMS per joint, the method and the sample counts, and the full
  parameters of the file and of the identified robot;
- ``identified.toml``: the robot file with its parameters corrected to the estimates;
- ``prediction.csv``: ``t, tau1..taun, tau1_predicted..taun_predicted`` (N·m | N) at the
  prepared samples (filtered like the regressor when the log was filtered);
- ``figures/tau.png`` (``.svg`` when asked): measured and predicted torque, a panel per joint;
- ``report.md`` and ``report.html``.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> import numpy as np
>>> from robomodel.description.robot_file import load_robot
>>> from robomodel.numeric.regressor_numeric import Regressor
>>> from robomodel.studies.identification.estimation import identify
>>> from robomodel.studies.identification.measurements import measurements_from_arrays
>>> robot = load_robot("pendulum2")
>>> y = Regressor(robot)
>>> t = np.linspace(0.0, 4.0, 200)
>>> q = np.stack([np.sin(1.3 * t), np.cos(2.1 * t)], axis=1)
>>> qd = np.stack([1.3 * np.cos(1.3 * t), -2.1 * np.sin(2.1 * t)], axis=1)
>>> qdd = np.stack([-1.69 * np.sin(1.3 * t), -4.41 * np.cos(2.1 * t)], axis=1)
>>> result = identify(robot, measurements_from_arrays(t, q, y(q, qd, qdd) @ y.values, qd, qdd))
>>> with tempfile.TemporaryDirectory() as tmp:
...     files = write_identification(result, Path(tmp) / "id", formats=("png",))
...     sorted(p.name for p in files)[:4]
['identified.json', 'identified.toml', 'prediction.csv', 'report.html']
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robomodel.core.formatting import format_number
from robomodel.description.robot_file_writer import robot_file_text
from robomodel.reports import figures as plots
from robomodel.reports.results_folder import ResultsFolder
from robomodel.studies.identification.estimation import Identification

__all__ = ["identification_summary", "prediction_csv", "write_identification"]


def _base_units(result: Identification) -> list[str]:
    """The unit of each base parameter: that of the parameter it is named after."""
    units = dict(zip(result.regressor.names, result.regressor.units, strict=True))
    return [units[name] for name in result.base.names]


def identification_summary(result: Identification) -> dict:
    """What ``identified.json`` holds, as plain data."""
    y, samples = result.regressor, result.samples
    force_units = [j.force_unit for j in result.robot.joints]
    return {
        "robot": result.robot.name,
        "robot_source": result.robot.source,
        "data": samples.source,
        "method": result.method,
        "consistent": result.consistent,
        "samples": samples.size,
        "fit_samples": result.fit_samples,
        "preparation": {
            "text": samples.describe(),
            "derived_rates": samples.derived,
            "cutoff_hz": samples.cutoff,
            "filter_order": samples.order if samples.cutoff is not None else None,
            "edge_samples_dropped": samples.edge,
            "rate_hz": samples.rate,
        },
        "condition_number": result.condition,
        "residual_rms": result.residual_rms,
        "residual_rms_units": force_units,
        "joint_sigma": result.joint_sigma,
        "base": {
            "count": result.base.count,
            "names": list(result.base.names),
            "expressions": list(result.base.expressions),
            "units": _base_units(result),
            "estimates": result.estimates,
            "deviations": result.deviations,
            "relative_deviations_percent": result.relative_deviations,
            "least_squares": result.least_squares,
            "file_values": result.base.values(y.values),
        },
        "parameters": {
            "names": list(y.names),
            "units": list(y.units),
            "file": y.values,
            "identified": result.parameters,
        },
        "notes": list(result.notes),
    }


def prediction_csv(result: Identification) -> str:
    """``t, tau1..taun, tau1_predicted..taun_predicted`` as CSV text (full precision)."""
    s = result.samples
    n = s.tau.shape[1]
    header = ["t", *(f"tau{j}" for j in range(1, n + 1))]
    header += [f"tau{j}_predicted" for j in range(1, n + 1)]
    data = np.column_stack([s.t, s.tau, result.predicted])
    lines = [",".join(header)] + [",".join(repr(float(v)) for v in row) for row in data]
    return "\n".join(lines) + "\n"


def _report(result: Identification, figures: list[str]) -> str:
    s = result.samples
    how = (
        "weighted least squares (per joint, Gautier)"
        if result.method == "wls"
        else "ordinary least squares"
    )
    if result.consistent:
        how += ", physically consistent (log-Cholesky pseudo-inertias)"
    lines = [
        f"# Identification of {result.robot.name}",
        "",
        f"From `{s.source}` starting from `{result.robot.source}`: {s.describe()}. "
        f"Method: {how}; {result.fit_samples} samples in the fit.",
        "",
        f"Condition number of the base regressor: {format_number(result.condition)}.",
        "",
        "| base parameter | expression | estimate | deviation | relative (%) | file |",
        "|---|---|---|---|---|---|",
    ]
    file_values = result.base.values(result.regressor.values)
    units = _base_units(result)
    for k, name in enumerate(result.base.names):
        rel = result.relative_deviations[k]
        lines.append(
            f"| {name} ({units[k]}) | `{result.base.expressions[k]}` | "
            f"{format_number(result.estimates[k], 6)} | {format_number(result.deviations[k])} | "
            f"{format_number(rel, 3)} | {format_number(file_values[k], 6)} |"
        )
    lines += ["", "| joint | residual RMS | σ of the OLS residual |", "|---|---|---|"]
    for j, joint in enumerate(result.robot.joints):
        unit = joint.force_unit
        lines.append(
            f"| {j + 1} | {format_number(result.residual_rms[j])} {unit} | "
            f"{format_number(result.joint_sigma[j])} {unit} |"
        )
    if result.notes:
        lines += ["", *(f"- {note}" for note in result.notes)]
    lines += [
        "",
        "`identified.toml` is the robot file with its base parameters set to the estimates "
        "and its other parameters changed as little as possible.",
    ]
    if figures:
        lines += ["", "## Measured and predicted torques", ""]
        lines += [f"![{name}]({name})" for name in figures]
    return "\n".join(lines) + "\n"


def write_identification(
    result: Identification,
    out: str | Path,
    *,
    figures: bool = True,
    formats: Sequence[str] = plots.FORMATS,
) -> list[Path]:
    """Write ``result`` into the folder ``out`` (created or replaced); returns the paths.

    Parameters
    ----------
    result
        From :func:`~robomodel.studies.identification.estimation.identify`.
    out
        The results folder (see :class:`~robomodel.reports.results_folder.ResultsFolder`).
    figures
        Draw measured against predicted torque, a panel per joint (``figures/tau``).
    formats
        Picture formats of the figures: PNG by default, ``("png", "svg")`` adds SVG; empty:
        none.
    """
    with ResultsFolder(out) as folder:
        folder.json("identified.json", identification_summary(result))
        folder.text("identified.toml", robot_file_text(result.identified, header=result.header()))
        folder.text("prediction.csv", prediction_csv(result))
        names: list[str] = []
        if figures and formats and result.samples.size >= 2:
            panels = [
                (
                    f"tau{j + 1} ({joint.force_unit})",
                    [("measured", result.samples.tau[:, j]), ("predicted", result.predicted[:, j])],
                )
                for j, joint in enumerate(result.robot.joints)
            ]
            figs = {
                "tau": plots.comparison_panels(
                    result.samples.t, panels, "drive forces: measured and predicted"
                )
            }
            folder.figures(figs, formats=formats)
            ext = "png" if "png" in formats else formats[0]
            names = [f"figures/{key}.{ext}" for key in figs]
        folder.report(_report(result, names), title=f"identification of {result.robot.name}")
    return folder.files
