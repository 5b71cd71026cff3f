"""Copy a trained run (or its best evaluation) into a small, self-describing agent folder.

Usage::

    python -m train.export RUN_DIR DEST [--best | --checkpoint STEPS]

``DEST`` receives only ``model.zip``, ``vecnormalize.pkl`` and ``config.yml``; the config gains
``command`` (the training command lines from ``command.txt``), ``export_command``, ``source_run``
and, with ``--best``, the timestep at which the EvalCallback selected the model. This is how
``train/pretrained/<env id>/`` is produced (see docs/training.md). ``export_command`` marks the
folder as an export (:data:`train.rundir.SNAPSHOT_KEYS`): ``train.train --resume`` refuses it
and ``--init-from`` fine-tunes from it into a new run. ``DEST`` may be new, empty or an earlier export
(it is replaced), never a training run, other files or the exported folder itself.

With ``--checkpoint STEPS`` the model is the CheckpointCallback's save after ``STEPS`` env steps
(``RUN_DIR/checkpoints/model_<STEPS>_steps.zip`` and its statistics) and the config is the run's,
with ``checkpoint_timesteps: STEPS``: how a run's checkpoints are scored one by one on
validation seeds.
"""

from __future__ import annotations

import shlex
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path

import yaml

from baselines.cli import ArgumentParser, check_output_dir, make_output_dir, one_line_errors
from train import rundir


def checkpoint_steps(run_dir: str | Path) -> list[int]:
    """The env steps of ``run_dir``'s checkpoints (``checkpoints/model_<STEPS>_steps.zip``), sorted."""
    d = Path(run_dir) / rundir.CHECKPOINTS
    names = (p.name.split("_") for p in d.glob("model_*_steps.zip")) if d.is_dir() else ()
    return sorted(int(n[1]) for n in names if len(n) == 3 and n[1].isdigit())


def checkpoint_files(run_dir: str | Path, steps: int) -> tuple[Path, Path]:
    """The model and statistics files of ``run_dir``'s checkpoint after ``steps`` env steps.

    Raises:
        ValueError: if the run has no such checkpoint (naming the steps it has).
    """
    d = Path(run_dir) / rundir.CHECKPOINTS
    model, stats = d / f"model_{steps}_steps.zip", d / f"model_vecnormalize_{steps}_steps.pkl"
    if not model.is_file():
        have = ", ".join(map(str, checkpoint_steps(run_dir))) or "none"
        raise ValueError(f"{run_dir} has no checkpoint at {steps} steps (it has: {have})")
    return model, stats


def export_run(run_dir: str | Path, dest: str | Path, best: bool = False,
               export_command: str | None = None, checkpoint: int | None = None) -> Path:
    """Write the agent folder ``dest`` from ``run_dir`` (``run_dir/best`` with ``best=True``,
    the checkpoint after ``checkpoint`` env steps if given)."""
    from train.agent import load_files, load_run

    run = Path(run_dir)
    if best and checkpoint is not None:
        raise ValueError("export either the best model or a checkpoint, not both")
    check_output_dir(dest, "DEST")  # before loading the model: a bad path is the cheaper mistake
    src = run / rundir.BEST if best else run
    files = (src / rundir.MODEL, src / rundir.VECNORM)
    if checkpoint is None:
        load_run(src)  # validates every file (clear ValueError if missing/corrupt)
    else:
        files = checkpoint_files(run, checkpoint)
        load_files(*files, rundir.read_config(run), run)  # validates both files, as load_run does
    out = Path(dest)
    if out.resolve() == src.resolve() or out.resolve() == run.resolve():
        raise ValueError(f"{dest} is the folder being exported: export into another folder")
    if out.is_dir() and any(out.iterdir()):
        try:
            held = rundir.read_config(out)
        except ValueError:
            held = {}
        # Only an earlier export (its config.yml has export_command) is replaced: a run, a run's
        # best/ or the user's own files may hold what cannot be made again.
        if "export_command" not in held:
            what = ("a training run (or an unreadable config.yml)" if (out / rundir.CONFIG).is_file()
                    else "files")
            raise ValueError(f"{dest} holds {what}, not an earlier export: export into a new or empty "
                             "folder")
    cfg = rundir.read_config(src)
    top = rundir.read_config(run)
    if checkpoint is not None:
        cfg["timesteps_done"] = cfg["checkpoint_timesteps"] = int(checkpoint)
    commands = (run / rundir.COMMAND).read_text().splitlines() if (run / rundir.COMMAND).is_file() else []
    cfg["command"] = commands
    how = ["--best"] if best else [] if checkpoint is None else ["--checkpoint", str(checkpoint)]
    cfg["export_command"] = export_command or shlex.join(
        ["python", "-m", "train.export", str(run), str(dest), *how])
    cfg["source_run"] = str(run)
    cfg["wall_seconds_total_run"] = top.get("wall_seconds")
    cfg["timesteps_total_run"] = top.get("timesteps_done")
    make_output_dir(out, "DEST")
    for path, name in zip(files, (rundir.MODEL, rundir.VECNORM), strict=True):
        if path.is_file():
            shutil.copyfile(path, out / name)
    (out / rundir.CONFIG).write_text(yaml.safe_dump(cfg, sort_keys=False))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m train.export", description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir")
    p.add_argument("dest")
    how = p.add_mutually_exclusive_group()
    how.add_argument("--best", action="store_true",
                     help="export RUN_DIR/best (the model selected on eval seeds)")
    how.add_argument("--checkpoint", type=int, metavar="STEPS",
                     help="export the checkpoint saved after STEPS env steps (RUN_DIR/checkpoints)")
    args = p.parse_args(argv)

    def body() -> int:
        out = export_run(args.run_dir, args.dest, args.best, checkpoint=args.checkpoint)
        print(f"exported to {out}")
        return 0

    return one_line_errors(body, (ValueError, OSError))


if __name__ == "__main__":
    sys.exit(main())
