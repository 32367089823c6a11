"""The Python API for scripts and notebooks, exported at the top of the package.

``snakectl.load_scenario`` (scenario.py), ``snakectl.run`` and :class:`Run` (run.py),
``snakectl.check`` and :class:`Check` (check.py: the ``expect:`` bounds, over replicates),
``snakectl.sweep`` and :class:`Study` (study.py), ``snakectl.compare`` and :class:`Comparison`
(compare.py); a run's time series as a DataFrame (frame.py); what ``show()`` displays in a
notebook (display.py). The command line is a thin layer over the same functions.
"""
