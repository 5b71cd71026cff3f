"""Run an rl-baselines3-zoo command with the project's env ids registered.

Usage::

    python -m train.zoo_cli COMMAND [zoo arguments ...]
    python -m train.zoo_cli record_video --algo ppo --env uav_chase_env/HoverChase-v0 -f logs -n 400

``rl_zoo3.train`` and ``rl_zoo3.enjoy`` register third-party envs with ``--gym-packages``;
``rl_zoo3.record_video`` and ``rl_zoo3.record_training`` have no such flag and look the id up in
Gymnasium's registry before making anything, so neither the bare id nor the
``uav_chase_env:<id>`` form works there. This runner imports :mod:`uav_chase_env` (registering the
ids) and then runs ``rl_zoo3.<COMMAND>`` as ``python -m`` would, with the remaining arguments
(``COMMAND --help`` prints the zoo command's own help).

The zoo checks its arguments with ``assert cond, "message"`` and ``ValueError`` (an unknown env
id, a missing log folder or model): those end in one ``error: ...`` line and status 2. An
assertion without a message is an internal invariant of the zoo, not an argument check, and
keeps its traceback.
"""

from __future__ import annotations

import runpy
import sys
from collections.abc import Sequence

COMMANDS = ("train", "enjoy", "record_video", "record_training")


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rl_zoo3.<argv[0]>`` with ``argv[1:]``; returns its exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] in (["-h"], ["--help"]):
        print(__doc__.strip())
        return 0
    if not argv or argv[0] not in COMMANDS:
        got = repr(argv[0]) if argv else "nothing"
        print(f"error: expected a zoo command ({', '.join(COMMANDS)}) and its arguments, got {got}",
              file=sys.stderr)
        return 2
    import importlib.util

    if importlib.util.find_spec("rl_zoo3") is None:
        print("error: rl_zoo3 is not installed (pip install -e \".[zoo]\")", file=sys.stderr)
        return 2
    import uav_chase_env  # noqa: F401  (registers the ids for the zoo's registry look-ups)

    saved = sys.argv
    sys.argv = [f"rl_zoo3.{argv[0]}", *argv[1:]]
    try:
        runpy.run_module(f"rl_zoo3.{argv[0]}", run_name="__main__", alter_sys=True)
    except SystemExit as e:  # the zoo's argparse / sys.exit: pass its status on
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    except (AssertionError, ValueError) as e:
        if isinstance(e, AssertionError) and not e.args:
            raise
        print(f"error: rl_zoo3.{argv[0]}: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    finally:
        sys.argv = saved
    return 0


if __name__ == "__main__":
    sys.exit(main())
