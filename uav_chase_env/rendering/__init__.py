"""Rendering of a chase: the pygame top-down view used by ``render_mode="rgb_array"``/``"human"``.

``from uav_chase_env.rendering import ChaseRenderer`` does not import pygame; constructing a
renderer does (and raises an ``ImportError`` naming ``pip install 'uav-chase-env[render]'``
when it is missing). See ``docs/rendering.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from uav_chase_env.rendering._pygame import INSTALL_HINT, RenderDependencyMissing
from uav_chase_env.rendering.frame import world_prediction

if TYPE_CHECKING:
    from uav_chase_env.rendering.renderer import ChaseRenderer

__all__ = ["ChaseRenderer", "RenderDependencyMissing", "INSTALL_HINT", "world_prediction"]


def __getattr__(name: str) -> Any:
    # The renderer module is cheap (pygame is imported in ChaseRenderer.__init__), but keeping
    # it lazy means `import uav_chase_env.rendering.frame` from the envs costs nothing.
    if name == "ChaseRenderer":
        from uav_chase_env.rendering.renderer import ChaseRenderer

        return ChaseRenderer
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
