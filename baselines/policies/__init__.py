"""Classical chase policies with Stable-Baselines3's ``predict`` interface.

* :class:`PaperController`: the paper's FIR predictor, tracking law (7) and altitude law (12).
* :class:`NaiveController`: flies to the newest measurement.
* :class:`KalmanController`: a delay-aware constant-acceleration Kalman filter feeding the same laws.
* :class:`KalmanClimbController`: the same, climbing to the top of the band while it is blind.
* :class:`OrbitController`: fixed-wing loiter around the predicted prey.
* :class:`StandoffController`: fixed-wing Lyapunov-field standoff circle around the predicted prey.

Build each from the env it will act in, e.g. ``PaperController(env)``.
"""

from baselines.policies.base import ChasePolicy, config_of
from baselines.policies.kalman import KalmanClimbController, KalmanController
from baselines.policies.naive import NaiveController
from baselines.policies.orbit import OrbitController
from baselines.policies.paper import PaperController
from baselines.policies.standoff import StandoffController

__all__ = [
    "ChasePolicy",
    "KalmanClimbController",
    "KalmanController",
    "NaiveController",
    "OrbitController",
    "PaperController",
    "StandoffController",
    "config_of",
]
