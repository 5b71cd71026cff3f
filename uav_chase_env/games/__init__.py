"""Multi-agent games on the chase model (PettingZoo): ``pursuit_evasion_v0``.

Needs the ``game`` extra (``pip install "uav-chase-env[game]"``, PettingZoo).
"""

from uav_chase_env.games import pursuit_evasion_v0

__all__ = ["pursuit_evasion_v0"]
