"""Calibration of the twin against every figure the thesis measured (§4.7, §5.2-5.5, §8.1).

The package sits above ``controllers`` (it runs the identification, the compensated step
tests and the teach-and-replay on candidate plants) and below the ``tasrobot`` command.
Each measured figure is a `calibration.figure.Figure`: the thesis's value, the twin's,
the weight it has in the one objective and its residual.
"""

#: What every experiment imports, imported once by the cluster's fork server rather than
#: by each worker at its first task (`parallel.cluster.start_client`): the twin, the
#: figures' module and the §4.7 experiment, so the workers start in a moment. Each
#: worker imports the rest (the laboratory's fits and the identification, with SciPy's
#: optimisation and signal processing; never python-control) at its first task needing
#: it, while the other works: imported before the fork, they held back both workers'
#: first tasks (docs/decisions.md#calibration-start-up). Here, where naming them imports
#: nothing, so a command can start the fork server importing them while it imports the
#: calibration itself (`parallel.cluster.start_fork_server`).
WORKER_MODULES = (
    "twin.system",
    "calibration.measured",
    "identification.experiment",
)
