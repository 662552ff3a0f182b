"""Independent tasks on Dask: the embedded cluster the sweeps and the calibration share."""
