"""Analysis of a run, computed once here and recorded everywhere from here: summary metrics
(:mod:`~snakectl.analysis.metrics`), the non-slip validation of a physics run
(:mod:`~snakectl.analysis.slip`), and the ``expect:`` checks (:mod:`~snakectl.analysis.checks`)."""
