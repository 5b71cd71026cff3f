"""Record one chase with ``render_mode="rgb_array"`` and write it as a small animated GIF.

Usage::

    python scripts/make_chase_gif.py --out docs/chase.gif [--env hover|fixed_wing|ID]
        [--seed 0] [--policy paper] [--seconds 40] [--every 2] [--width 400] [--colors 40]
        [--still PATH]

The policy acts on the observation only (``predict(obs) -> (action, state)``); its estimate of
the prey's current position (``last_prediction``, chaser-relative) is handed to the renderer as
``env.unwrapped.policy_prediction``. Each frame is drawn after the policy has seen observation
``k`` and before the env steps, so the prediction and the scene refer to the same instant.
``--policy`` takes any spec of ``baselines.make_policy`` (``paper``, ``naive``, ``kalman``,
``orbit``, ``paper:gamma=5``, a run directory); ``newest`` (no dependency on ``baselines``)
flies to the newest measurement, which lags the prey by the sensing delay.
"""

from __future__ import annotations

import os
import sys
from typing import Any

import numpy as np

from baselines.cli import ArgumentParser

# Run from a checkout: make the repo's top-level packages (``baselines``) importable even when
# only ``uav_chase_env`` is installed.
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if REPO not in sys.path:
    sys.path.insert(1, REPO)

SHORT_IDS = {"hover": "uav_chase_env/HoverChase-v0", "fixed_wing": "uav_chase_env/FixedWingChase-v0"}


class NewestMeasurement:
    """Fly to the newest valid measurement (slot 0) at the start altitude; no delay compensation."""

    def __init__(self, env: Any) -> None:
        self.env = env.unwrapped
        self.last_prediction: np.ndarray | None = None

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        from uav_chase_env.core import observation

        slot = observation.slot_view(np.asarray(obs), self.env.config.history_len)[0]
        if slot[4] > 0.5:
            self.last_prediction = slot[:2].astype(np.float64)[None]
        rel = np.zeros(2) if self.last_prediction is None else self.last_prediction[0]
        wp = np.array([rel[0], rel[1], self.env.config.alt_start])
        return self.env.waypoint_to_action(wp, origin=(0.0, 0.0)), state


def make_policy(spec: str, env: Any) -> Any:
    """The policy of ``spec``: ``newest``, or a ``baselines.make_policy`` spec."""
    if spec == "newest":
        return NewestMeasurement(env)
    try:
        from baselines import make_policy as make
    except ImportError as exc:
        raise ValueError(
            f"policy {spec!r} needs the baselines package ({exc}); use --policy newest"
        ) from None
    return make(spec, env)


def record(env_id: str, seed: int, policy_spec: str, seconds: float | None, every: int) -> tuple[list, float]:
    """Frames (every ``every``-th step) of one chase and the env's ``dt``."""
    import gymnasium as gym

    import uav_chase_env  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        raise ValueError(f"unknown env {env_id!r}: use hover, fixed_wing or a registered env id")
    env = gym.make(env_id, render_mode="rgb_array")
    try:
        policy = make_policy(policy_spec, env)
        obs, _ = env.reset(seed=seed)
        dt = env.unwrapped.config.dt
        n_max = None if seconds is None else max(1, int(round(seconds / dt)))
        frames, k = [], 0
        while True:
            action, _ = policy.predict(obs, deterministic=True)
            env.unwrapped.policy_prediction = getattr(policy, "last_prediction", None)
            if k % every == 0:
                frames.append(env.render())
            obs, _, terminated, truncated, _ = env.step(action)
            k += 1
            if terminated or truncated or (n_max is not None and k >= n_max):
                env.unwrapped.policy_prediction = None
                frames.append(env.render())
                break
    finally:
        env.close()
    return frames, dt


def to_gif_frames(frames: list[np.ndarray], width: int, colors: int) -> list[Any]:
    """Frames scaled to ``width`` px (Lanczos) and quantised to one shared ``colors`` palette.

    One palette for the whole clip (median cut over a sample of frames) keeps GIF frames
    consistent, and few colours keep the file small. The renderer's marker colours are pinned
    into the palette: on their own they cover too few pixels to survive a median cut.
    """
    from PIL import Image

    from uav_chase_env.rendering import renderer as r

    h, w = frames[0].shape[:2]
    size = (min(width, w), max(1, round(h * min(width, w) / w)))
    images = [Image.fromarray(f).resize(size, Image.LANCZOS) if size != (w, h) else Image.fromarray(f)
              for f in frames]
    keys = [r.PREY, r.MEAS, r.PRED, r.CHASER, r.IN_VIEW, r.OUT_OF_VIEW, r.TEXT, (255, 255, 255), (110, 55, 0)]
    step = max(1, len(images) // 8)
    sample = Image.fromarray(np.concatenate([np.asarray(im) for im in images[::step]], axis=0))
    rest = sample.quantize(colors=max(2, colors - len(keys)), method=Image.Quantize.MEDIANCUT)
    values = [c for rgb in keys for c in rgb] + rest.getpalette()[: 3 * max(2, colors - len(keys))]
    palette = Image.new("P", (1, 1))
    palette.putpalette(values + [0] * (768 - len(values)))
    return [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="docs/chase.gif", help="GIF to write (default docs/chase.gif)")
    p.add_argument("--env", default="hover", help="hover, fixed_wing or a registered env id (default hover)")
    p.add_argument("--seed", type=int, default=0, help="reset seed (default 0)")
    p.add_argument("--policy", default="paper", help="baselines policy spec or 'newest' (default paper)")
    p.add_argument("--seconds", type=float, default=None,
                   help="stop after this many seconds (default: the episode)")
    p.add_argument("--every", type=int, default=2, help="keep every N-th step as a frame (default 2)")
    p.add_argument("--width", type=int, default=400, help="GIF width in pixels (default 400)")
    p.add_argument("--colors", type=int, default=40, help="GIF palette size, 16-256 (default 40)")
    p.add_argument("--still", default=None, help="also write the middle frame as a PNG here")
    args = p.parse_args(argv)
    try:
        if args.every < 1:
            raise ValueError(f"--every must be >= 1, got {args.every}")
        if args.width < 64:
            raise ValueError(f"--width must be >= 64, got {args.width}")
        if not 16 <= args.colors <= 256:
            raise ValueError(f"--colors must be in [16, 256], got {args.colors}")
        if args.seconds is not None and not args.seconds > 0:
            raise ValueError(f"--seconds must be > 0, got {args.seconds}")
        # Both files' folders first (created as --out's always was), before the minutes of
        # recording, so that a bad --still path never throws the GIF's work away.
        for path in filter(None, (args.out, args.still)):
            os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        env_id = SHORT_IDS.get(args.env, args.env)
        frames, dt = record(env_id, args.seed, args.policy, args.seconds, args.every)
        images = to_gif_frames(frames, args.width, args.colors)
        # Real-time playback; hold the last frame for a second.
        durations = [round(1000 * dt * args.every)] * (len(images) - 1) + [1000]
        images[0].save(args.out, format="GIF", save_all=True, append_images=images[1:],
                       duration=durations, loop=0)
        if args.still:
            images[len(images) // 2].convert("RGB").save(args.still, format="PNG")
    except (ValueError, OSError, ImportError, RuntimeError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"make_chase_gif: error: {msg}", file=sys.stderr)
        return 2
    size = os.path.getsize(args.out)
    print(f"wrote {args.out}: {len(images)} frames, {images[0].width}x{images[0].height} px, "
          f"{size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
