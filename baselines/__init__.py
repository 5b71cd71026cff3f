"""Reference policies and their evaluation for uav_chase_env.

* ``baselines.policies``: the paper's controller and other classical policies, all with
  Stable-Baselines3's ``predict`` interface;
* ``baselines.registry``: :func:`make_policy` from a name or an SB3 run directory;
* ``baselines.evaluate``: :func:`evaluate_policies` and the ``python -m baselines.evaluate`` CLI;
* ``baselines.metrics``: the tracking metrics;
* ``baselines.bounds``: reference bounds on the achievable in-view time (a clairvoyant plan of
  ``baselines.oracle`` and a reachability bound), which are not policies and not in the registry.
"""

from baselines.policies import (
    ChasePolicy,
    KalmanController,
    NaiveController,
    OrbitController,
    PaperController,
    StandoffController,
)
from baselines.registry import POLICIES, make_policy

__all__ = [
    "POLICIES",
    "ChasePolicy",
    "KalmanController",
    "NaiveController",
    "OrbitController",
    "PaperController",
    "StandoffController",
    "make_policy",
]
