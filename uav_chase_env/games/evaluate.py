"""The game's score: the fraction of steps the prey spends in view of a chaser."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from uav_chase_env.games.batch import GameBatch
from uav_chase_env.games.policies import BatchPolicy


def in_view_fractions(batch: GameBatch, chasers: list[Any], prey: Any, seeds: list[int],
                      on_step: Callable[[GameBatch, np.ndarray], None] | None = None) -> np.ndarray:
    """The fraction of its steps with the prey in view, for one episode per seed.

    Args:
        batch: a game batch of ``len(seeds)`` games (game ``g`` plays seed ``seeds[g]``).
        chasers: one policy per chaser; prey: the prey's policy (``games.policies``).
        seeds: the episodes' seeds.
        on_step: called as ``on_step(batch, live)`` after every step, before finished games are
            restarted (``live``: the games whose episode this step belongs to), e.g. to record
            trajectories.

    Returns:
        ``(len(seeds),)`` in-view fractions, game ``g``'s first episode.

    Raises:
        ValueError: as many seeds as games, one policy per chaser.
    """
    if len(seeds) != batch.G or len(chasers) != batch.k:
        raise ValueError(f"invalid arguments: {len(seeds)} seeds for {batch.G} games, {len(chasers)} "
                         f"chaser policies for {batch.k} chasers")
    cpols, ppol = [BatchPolicy(c) for c in chasers], BatchPolicy(prey)
    batch.reset(np.arange(batch.G), list(seeds))
    start = np.ones(batch.G, dtype=bool)
    live = np.ones(batch.G, dtype=bool)
    seen = np.zeros(batch.G)
    steps = np.zeros(batch.G)
    while live.any():
        co, po = batch.chaser_obs(), batch.prey_obs()
        ca = np.stack([pol.act(batch, co[:, j], start) for j, pol in enumerate(cpols)], 1)
        ca, pa = batch.check_actions(ca.reshape(-1, 3), ppol.act(batch, po, start))
        start[:] = False
        _, _, term, trunc = batch.step(ca, pa)
        seen += batch.in_view & live
        steps += live
        if on_step is not None:
            on_step(batch, live.copy())
        done = term | trunc
        live &= ~done
        if done.any():  # a finished game is restarted (and ignored) so the batch can step on
            batch.reset(np.flatnonzero(done))
            start |= done
    return seen / steps


def in_view_fraction(batch: GameBatch, chasers: list[Any], prey: Any, seeds: list[int]) -> float:
    """Mean over one episode per seed of the fraction of its steps with the prey in view
    (:func:`in_view_fractions`, same arguments)."""
    return float(np.mean(in_view_fractions(batch, chasers, prey, seeds)))
