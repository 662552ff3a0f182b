"""Calibration of the twin against every figure the thesis measured (§4.7, §5.2-5.5, §8.1).

The package sits above ``controllers`` (it runs the identification, the compensated step
tests and the teach-and-replay on candidate plants) and below the ``tasrobot`` command.
Each measured figure is a `calibration.figure.Figure`: the thesis's value, the twin's,
the weight it has in the one objective and its residual.
"""
