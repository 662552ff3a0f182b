"""Sweeps of the workbench's experiments on Dask (thesis §4.7, §5.5-5.6, §7.2d).

:mod:`sweep.spec` reads and checks a TOML spec, :mod:`sweep.runs` runs one row (a pure,
seeded function), :mod:`sweep.engine` runs a spec's rows on ``dask.distributed`` and
keeps each finished row, :mod:`sweep.table` writes the Parquet table and
:mod:`sweep.report` the summary and plots. Layers: ``tasrobot`` → ``sweep`` →
``controllers`` → ``identification`` → ``twin``.
"""
