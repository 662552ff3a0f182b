"""Calibration of the twin against every figure the thesis measured (§4.7, §5.2-5.5, §8.1).

The package sits above ``controllers`` (it runs the identification, the compensated step
tests and the teach-and-replay on candidate plants) and below the ``tasrobot`` command.
Each measured figure is a `calibration.figure.Figure`: the thesis's value, the twin's,
the weight it has in the one objective and its residual.
"""

#: What the experiments import, imported once by the cluster's fork server rather than
#: by each worker at its first task (`parallel.cluster.start_client`); here, where naming
#: them imports nothing, so a command can start the fork server importing them while it
#: imports the calibration itself (`parallel.cluster.start_fork_server`).
WORKER_MODULES = (
    "calibration.measured",
    "calibration.estimator_checks",
    "calibration.directional",
    "controllers.trajectory.replay",
    "identification.workflow",
    "lab.characterise",
    "lab.steptest",
    "twin.system",
)
