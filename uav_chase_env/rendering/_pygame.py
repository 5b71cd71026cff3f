"""Lazy, guarded import of pygame (the optional ``render`` extra)."""

from __future__ import annotations

import os
from types import ModuleType

from gymnasium.error import DependencyNotInstalled

INSTALL_HINT = "pip install 'uav-chase-env[render]'"


class RenderDependencyMissing(DependencyNotInstalled, ImportError):
    """pygame is not installed: catchable as ``ImportError`` or Gymnasium's ``DependencyNotInstalled``."""


def import_pygame() -> ModuleType:
    """Import and return pygame, or raise :class:`RenderDependencyMissing` with the install hint."""
    # pygame prints a banner on import unless told not to; a user's own setting wins.
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as e:
        raise RenderDependencyMissing(
            f"rendering needs pygame, which is not installed: run {INSTALL_HINT}"
        ) from e
    return pygame
