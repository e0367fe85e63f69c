"""`svsdp sweep`: a Monte Carlo robustness sweep of the closed loop. The
controller is designed once on the nominal plant; each sample runs the
scenario on a plant (and load) drawn from a spread file; Dask runs the
samples. spread.py: the spread file and the draws; sample.py: one sample's
settings, run and row; engine.py: Dask; report.py: the table, summary and
figures; run.py: a whole sweep (docs/sweep.md)."""
