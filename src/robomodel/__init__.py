"""robomodel: mathematical models of serial industrial robots.

The pipeline runs one way: a description (:mod:`robomodel.description.robot`,
:mod:`robomodel.description.robot_file`) → the symbolic model (:mod:`robomodel.symbolic.lagrange`)
→ compiled
numbers (:mod:`robomodel.compiled.model`) → studies (:mod:`robomodel.studies.simulation`) → reports.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("robomodel")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"
