"""Studies: sweeps of run configs, executed locally or on dask, stored resumably, reported.

spec (the validated study file) -> sweep (points -> validated run configs) -> executors (local
process pool, dask) -> store (one directory per run, named by the hash of its config) ->
report (report.md) and figures (figures/*.png), from the stored results alone.
"""
