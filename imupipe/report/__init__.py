"""Human-readable output: the Markdown report with PNG figures, the run and batch summary tables."""
