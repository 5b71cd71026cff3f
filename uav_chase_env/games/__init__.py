"""Multi-agent games on the chase model (PettingZoo): ``pursuit_evasion_v0`` (docs/game.md).

Needs the ``game`` extra (``pip install "uav-chase-env[game]"``: PettingZoo).
"""

try:
    import pettingzoo  # noqa: F401
except ImportError as e:  # pragma: no cover - depends on the installation
    raise ImportError('uav_chase_env.games needs PettingZoo: pip install "uav-chase-env[game]"') from e

from uav_chase_env.games import pursuit_evasion_v0

__all__ = ["pursuit_evasion_v0"]
