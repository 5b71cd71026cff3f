"""Sweeps on Ray behind ``python -m train.sweep``.

* :mod:`train.sweeps.grid`: ``key=v1,v2`` grids, cells, cell ids, search ranges;
* :mod:`train.sweeps.runtime`: starting or joining Ray;
* :mod:`train.sweeps.eval_sweep`: :func:`run_eval_sweep`, policies x env-kwarg grid, one Ray
  task per cell;
* :mod:`train.sweeps.train_sweep`: :func:`run_train_sweep`, multi-seed training and Optuna
  search with Ray Tune;
* :mod:`train.sweeps.tables`: CSV tables, seed summaries and heatmaps.

Importing this package does not import Ray, torch or Stable-Baselines3.
"""
