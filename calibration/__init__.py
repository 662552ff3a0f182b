"""Calibration of the twin against every figure the thesis measured (§4.7, §5.2-5.5, §8.1).

The package sits above ``controllers`` (it runs the identification, the compensated step
tests and the teach-and-replay on candidate plants) and below the ``tasrobot`` command.
Each measured figure is a `calibration.figure.Figure`: the thesis's value, the twin's,
the weight it has in the one objective and its residual.
"""

#: What every experiment imports, imported once by the cluster's fork server rather than
#: by each worker at its first task (`parallel.cluster.start_client`): the twin, the
#: figures' module, the §4.7 experiment, and SciPy's signal processing and optimisation
#: (the steps' smoothing, the fits: every worker needs them, and each importing them
#: cost both busy cores their import). The project's own laboratory and identification
#: modules are cheap and each worker imports those it needs at its first task; none
#: needs python-control (docs/decisions.md#calibration-start-up). Here, where naming
#: them imports nothing, so a command can start the fork server importing them while it
#: imports the calibration itself (`parallel.cluster.start_fork_server`).
WORKER_MODULES = (
    "twin.system",
    "calibration.measured",
    "identification.experiment",
    "scipy.signal",
    "scipy.optimize",
)
