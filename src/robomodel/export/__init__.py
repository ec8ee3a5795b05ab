"""Controller-ready code of a robot's model: standalone C, Python and Octave/MATLAB.

The exported code needs nothing of robomodel at run time. Every language prints the same
kernel plan (:mod:`robomodel.compiled.kernel_plan`) and offers the same functions
(:data:`robomodel.export.interface.FUNCTIONS`).
"""
