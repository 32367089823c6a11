"""Studies: a scenario run over grids, zipped lists, random draws and seeds, on this machine's
worker processes or a Dask cluster, into one results table and its figures.

:func:`~snakectl.study.points.load_study` reads and validates a study file and its points;
:func:`~snakectl.study.sweep.sweep` runs them on an executor
(:class:`~snakectl.study.pool.LocalPool` or :class:`~snakectl.study.cluster.DaskExecutor`).
The modules are imported on use: a worker process starts with none of them loaded.
"""
