"""Design studies: a study file's parameters -> design points -> FEA runs on Dask -> one table.

* :mod:`validation.sweep.spec`: the study file (pydantic) and its designs (grid, list, Latin
  hypercube via ``scipy.stats.qmc``);
* :mod:`validation.sweep.overrides`: a point's parameters applied to the base case;
* :mod:`validation.sweep.pipeline`: one point end to end (mesh, solve, metrics);
* :mod:`validation.sweep.store`: the results table (SQLite, one row per point, keyed by the
  hash of the point's inputs; durable to ``kill -9``), exported to Parquet;
* :mod:`validation.sweep.engine`: execution on ``dask.distributed``;
* :mod:`validation.sweep.plots`: each metric against each parameter, response surfaces.
"""
