"""Watch or record a trained agent.

Usage::

    python -m train.enjoy RUN_DIR|ZOO_RUN|MODEL.zip [--env ID] [--episodes N] [--record out.mp4|out.gif]
        [--seed S] [--env-kwargs key=value ...] [--frame-skip K]

``RUN_DIR`` is a ``train.train`` run, an rl-baselines3-zoo run folder (``logs/<algo>/<env>_<N>/``)
or a bare SB3 model zip (no normalisation statistics; ``--env`` names its env). Recurrent
policies get their LSTM state back each step and a fresh one each episode.

Without ``--record`` it opens a window (``render_mode="human"``) when a display is available and
otherwise just runs headless and prints the episode statistics. With ``--record`` it renders
``rgb_array`` frames (no display needed) and writes an MP4 (imageio-ffmpeg) or a GIF.
Episode ``j`` is a fresh env seeded ``seed + j`` (default seed 1000: the held-out range).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from baselines.cli import ArgumentParser, nonnegative_int, positive_int
from train.common import HELDOUT_SEED_START, parse_env_kwargs

RECORD_SUFFIXES = (".mp4", ".gif")


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog="python -m train.enjoy", description="Watch or record a trained agent.")
    p.add_argument("run_dir", help="run folder (model.zip, vecnormalize.pkl, config.yml), "
                                   "rl-baselines3-zoo run folder, or a model zip")
    p.add_argument("--env", help="env id (needed for a bare model zip; must match a run's own)")
    p.add_argument("--episodes", type=positive_int, default=1, help="episodes to run (default 1)")
    p.add_argument("--seed", type=nonnegative_int, default=HELDOUT_SEED_START,
                   help="seed of the first episode")
    p.add_argument("--record", metavar="OUT", help="write the frames to OUT (.mp4 or .gif)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="override env config fields of the run (e.g. delay=1.0)")
    p.add_argument("--frame-skip", type=positive_int, default=None,
                   help="record every K-th frame (default 1 for mp4, 2 for gif)")
    p.add_argument("--stochastic", action="store_true", help="sample actions instead of the mean")
    return p


class _Recorder:
    """Streams frames into an MP4, or collects them for a GIF."""

    def __init__(self, path: Path, fps: float) -> None:
        import imageio.v2 as iio

        self.path, self.fps = path, fps
        self.frames: list[np.ndarray] = []
        self.writer = None
        if path.suffix.lower() == ".mp4":
            self.writer = iio.get_writer(str(path), fps=fps, macro_block_size=1)

    def add(self, frame: np.ndarray) -> None:
        if self.writer is not None:
            self.writer.append_data(frame)
        else:
            self.frames.append(frame)

    def close(self) -> int:
        if self.writer is not None:
            self.writer.close()
            return 1
        import imageio.v3 as iio3

        if self.frames:
            iio3.imwrite(str(self.path), np.stack(self.frames), extension=".gif",
                         duration=int(round(1000.0 / self.fps)), loop=0)
        return len(self.frames)


def check_record_path(path: Path) -> None:
    """Refuse a ``--record`` target that could not be written, before any episode is played.

    Raises:
        ValueError: the suffix is not ``.mp4`` / ``.gif``, the path is a folder, its folder does
            not exist or is not writable, or the writer for the suffix is not installed.
    """
    if path.suffix.lower() not in RECORD_SUFFIXES:
        raise ValueError(f"--record {path}: the file must end in .mp4 or .gif")
    if path.is_dir():
        raise ValueError(f"--record {path}: is a folder, give a file name")
    folder = path.parent
    if not folder.is_dir():
        raise ValueError(f"--record {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise ValueError(f"--record {path}: not writable")
    import importlib.util

    module = "imageio_ffmpeg" if path.suffix.lower() == ".mp4" else "imageio"
    if importlib.util.find_spec(module) is None:
        raise ValueError(f"--record {path}: needs the {module} package (the render extra)")


def run(args: argparse.Namespace) -> list[dict[str, float]]:
    """Run the episodes; returns their statistics."""
    import gymnasium as gym

    from train.agent import load_agent
    from train.common import check_env_kwargs, resolve_env_id

    if args.episodes < 1:
        raise ValueError(f"invalid --episodes={args.episodes}: must be >= 1")
    record = Path(args.record) if args.record else None
    if record is not None:
        check_record_path(record)
    if args.env is not None:
        resolve_env_id(args.env)  # a clear error before loading anything
    policy = load_agent(args.run_dir, env_id=args.env)
    env_id = policy.config.get("env")
    if env_id is None:
        raise ValueError(f"{args.run_dir} records no env: pass --env HoverChase-v0 or FixedWingChase-v0")
    if args.env is not None and resolve_env_id(args.env)[0] != resolve_env_id(env_id)[0]:
        raise ValueError(f"--env {args.env} does not match the run's env {env_id}")
    env_kwargs = dict(policy.config.get("env_kwargs") or {})
    env_kwargs.update(parse_env_kwargs(args.env_kwargs))
    check_env_kwargs(env_id, env_kwargs)
    has_display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    render_mode = "rgb_array" if record is not None else ("human" if has_display else None)
    env = gym.make(resolve_env_id(env_id)[0], render_mode=render_mode, **env_kwargs)
    if int(np.prod(env.observation_space.shape)) != policy.obs_dim:
        env.close()
        raise ValueError(f"{args.run_dir}: the model expects {policy.obs_dim}-dim observations but the env "
                         f"gives {int(np.prod(env.observation_space.shape))} (env kwargs {env_kwargs})")
    skip = args.frame_skip or (2 if record is not None and record.suffix.lower() == ".gif" else 1)
    fps = env.metadata.get("render_fps", 10) / skip
    recorder = None
    stats = []
    try:
        for ep in range(args.episodes):
            obs, _ = env.reset(seed=args.seed + ep)
            ret, steps, in_view, done = 0.0, 0, 0, False
            state, start = None, np.ones(1, dtype=bool)
            while not done:
                if render_mode is not None:
                    try:
                        frame = env.render()
                    except ImportError as e:
                        raise ValueError(f"rendering is not available ({e}); install the render extra"
                                         ) from None
                    if record is not None and steps % skip == 0:
                        if recorder is None:
                            recorder = _Recorder(record, fps)
                        recorder.add(np.asarray(frame))
                action, state = policy.predict(obs, state=state, episode_start=start,
                                               deterministic=not args.stochastic)
                start[:] = False
                obs, r, term, trunc, info = env.step(action)
                ret += float(r)
                steps += 1
                in_view += bool(info["visible"])  # in the camera's view and line of sight
                done = term or trunc
            # The episode's own horizon (baselines.evaluate's): the config's, or a replayed track's
            # if shorter, within the registration's max_episode_steps.
            horizon = int(env.unwrapped.state.ep_len[0])
            if env.spec is not None and env.spec.max_episode_steps:
                horizon = min(horizon, env.spec.max_episode_steps)
            # As baselines.metrics: in view over the episode's steps, and over the horizon.
            stats.append({"seed": args.seed + ep, "return": ret, "steps": steps,
                          "in_view_fraction": in_view / max(steps, 1),
                          "in_view_horizon_fraction": in_view / max(horizon, steps, 1), "lost": bool(term)})
            print(f"episode {ep} (seed {args.seed + ep}): return {ret:.1f}, {steps} steps, "
                  f"in view {100 * stats[-1]['in_view_fraction']:.1f}% of them "
                  f"({100 * stats[-1]['in_view_horizon_fraction']:.1f}% of the horizon)"
                  f"{', lost' if term else ''}")
    finally:
        env.close()
        if recorder is not None:
            recorder.close()
            print(f"recorded {record}")
    return stats


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        run(args)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
