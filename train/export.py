"""Copy a trained run (or its best evaluation) into a small, self-describing agent folder.

Usage::

    python -m train.export RUN_DIR DEST [--best]

``DEST`` receives only ``model.zip``, ``vecnormalize.pkl`` and ``config.yml``; the config gains
``command`` (the training command lines from ``command.txt``), ``export_command``, ``source_run``
and, with ``--best``, the timestep at which the EvalCallback selected the model. This is how
``train/pretrained/<env id>/`` is produced (see docs/training.md). ``export_command`` marks the
folder as an export (:data:`train.rundir.SNAPSHOT_KEYS`): ``train.train --resume`` refuses it
and ``--init-from`` fine-tunes from it into a new run. ``DEST`` may be an earlier export (it is
replaced), never a training run or the exported folder itself.
"""

from __future__ import annotations

import shlex
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path

import yaml

from baselines.cli import ArgumentParser
from train import rundir


def export_run(run_dir: str | Path, dest: str | Path, best: bool = False,
               export_command: str | None = None) -> Path:
    """Write the agent folder ``dest`` from ``run_dir`` (``run_dir/best`` with ``best=True``)."""
    from train.agent import load_run

    run = Path(run_dir)
    src = run / rundir.BEST if best else run
    load_run(src)  # validates every file (clear ValueError if missing/corrupt)
    out = Path(dest)
    if out.resolve() == src.resolve() or out.resolve() == run.resolve():
        raise ValueError(f"{dest} is the folder being exported: export into another folder")
    if (out / rundir.CONFIG).is_file():
        try:
            marker = rundir.snapshot_marker(rundir.read_config(out))
        except ValueError:
            marker = None
        if marker is None:  # only an earlier export may be replaced, never a run
            raise ValueError(f"{dest} holds a training run (or an unreadable config.yml), not an "
                             "export: export into a new folder")
    cfg = rundir.read_config(src)
    top = rundir.read_config(run)
    commands = (run / rundir.COMMAND).read_text().splitlines() if (run / rundir.COMMAND).is_file() else []
    cfg["command"] = commands
    cfg["export_command"] = export_command or shlex.join(
        ["python", "-m", "train.export", str(run), str(dest), *(["--best"] if best else [])])
    cfg["source_run"] = str(run)
    cfg["wall_seconds_total_run"] = top.get("wall_seconds")
    cfg["timesteps_total_run"] = top.get("timesteps_done")
    out.mkdir(parents=True, exist_ok=True)
    for name in (rundir.MODEL, rundir.VECNORM):
        shutil.copyfile(src / name, out / name)
    (out / rundir.CONFIG).write_text(yaml.safe_dump(cfg, sort_keys=False))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m train.export", description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir")
    p.add_argument("dest")
    p.add_argument("--best", action="store_true",
                   help="export RUN_DIR/best (the model selected on eval seeds)")
    args = p.parse_args(argv)
    try:
        out = export_run(args.run_dir, args.dest, args.best)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"exported to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
