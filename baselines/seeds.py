"""The project's seed ranges, kept disjoint so held-out results are never seen in training,
tuning or model selection.

* training and tuning: seeds in ``[0, TRAIN_SEED_END)`` (``train.train`` seeds sub-env ``i`` of a
  run with ``--seed S`` as ``S + i``; ``baselines.tune`` evaluates seeds ``S .. S + N - 1``);
* held-out comparison (docs/results.md): ``baselines.evaluate --seed HELDOUT_SEED_START``, i.e.
  seeds in ``[HELDOUT_SEED_START, EVAL_SEED_START)``;
* model selection (EvalCallback, ``eval.json``): seeds ``EVAL_SEED_START + j``.
"""

TRAIN_SEED_END = 1000
HELDOUT_SEED_START = 1000
EVAL_SEED_START = 10_000
