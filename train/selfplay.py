"""Self-play on the pursuit-evasion game: alternating SB3 best responses.

Usage::

    python -m train.selfplay --airframe hover --prey-dynamics free --rounds R
        --timesteps-per-round T --out runs/pe_hover [--seed S] [--n-envs N]
        [--eval-episodes E] [--env-kwargs key=value ...] [--chaser-init AGENT_DIR]
        [--export PAIR_DIR]

Round ``r`` trains a prey (PPO) against the frozen chaser of round ``r - 1`` (round 0's
chaser is the paper's controller), then a chaser against that frozen prey, each on ``N``
batched games (:class:`train.game_vec.GameSideVecEnv`); from round 2 on a side starts from its
own previous model, round 1's chaser from ``--chaser-init`` if given (an agent whose
observation and action shapes are the game chaser's, checked before anything is written). The
run folder holds ``selfplay.yml`` (the settings), ``round_XX/{prey,chaser}.zip`` with their
``*_vecnormalize.pkl`` statistics, and ``results.json``: the in-view fraction of every chaser
(paper, kalman, orbit for the fixed wing, each round's learned chaser) against every prey (each
scripted prey of ``uav_chase_env.games.policies``, each round's learned prey) on held-out seeds
(``baselines.seeds.HELDOUT_SEED_START`` on), and each model's env steps and wall time. Running
the same command again resumes: finished models are kept, missing ones trained, missing matrix
entries evaluated (``--rounds`` may grow; the other settings must match). ``--export`` then
copies the last round's pair into a folder (:func:`export_pair`).
"""

from __future__ import annotations

import json
import pickle
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from baselines.cli import (
    ArgumentParser,
    check_output_dir,
    make_output_dir,
    nonnegative_int,
    one_line_errors,
    positive_int,
)
from baselines.seeds import HELDOUT_SEED_START
from train import rundir
from train.common import airframe_of, parse_env_kwargs, training_seeds

#: Settings that must match when a run is resumed.
FIXED_SETTINGS = ("airframe", "prey_dynamics", "timesteps_per_round", "seed", "n_envs", "eval_episodes",
                  "env_kwargs", "chaser_init")


def build_parser() -> ArgumentParser:
    p = ArgumentParser(prog="python -m train.selfplay", description=__doc__.split("\n\n")[0])
    p.add_argument("--airframe", choices=("hover", "fixed_wing"), required=True)
    p.add_argument("--prey-dynamics", choices=("road", "free"), required=True)
    p.add_argument("--rounds", type=positive_int, required=True, help="best-response rounds R")
    p.add_argument("--timesteps-per-round", type=positive_int, required=True,
                   help="timesteps of each side's training per round")
    p.add_argument("--out", required=True, help="run folder (resumed if it exists)")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="training seed (default 0)")
    p.add_argument("--n-envs", type=positive_int, default=64,
                   help="training games, stepped as one batch (default 64)")
    p.add_argument("--eval-episodes", type=positive_int, default=20,
                   help="held-out episodes per matrix entry (default 20)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="game arguments (ChaseConfig fields, prey_sensing_delay=...)")
    p.add_argument("--chaser-init", default=None, metavar="AGENT_DIR",
                   help="round 1's chaser starts from this chase agent (a folder with model.zip and "
                        "vecnormalize.pkl, e.g. train/pretrained/HoverChase-v0; default: from scratch)")
    p.add_argument("--export", default=None, metavar="PAIR_DIR",
                   help="afterwards copy the last round's pair into this folder (see export_pair)")
    return p


# --------------------------------------------------------------------------- frozen policies
class FrozenModel:
    """A saved SB3 model and its ``VecNormalize`` statistics as a fixed game policy."""

    def __init__(self, model_path: Path, stats_path: Path) -> None:
        from stable_baselines3 import PPO

        self.model = PPO.load(str(model_path), device="cpu")
        with open(stats_path, "rb") as f:
            self.norm = pickle.load(f)  # a VecNormalize without its venv: its statistics
        self.observation_space = self.model.observation_space

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        del state, episode_start
        return self.model.predict(self.norm.normalize_obs(observation), deterministic=deterministic)


def classical_chasers(airframe: str) -> list[str]:
    """The classical chasers of the matrix."""
    return ["paper", "kalman"] + (["orbit"] if airframe == "fixed_wing" else [])


def scripted_preys(prey_dynamics: str) -> list[str]:
    """The scripted preys of the matrix (the evasive and fleeing preys ignore roads: free only)."""
    return ["straight"] + (["evasive", "flee"] if prey_dynamics == "free" else [])


def _policy(name: str, run: Path, cfg) -> Any:
    """A policy of the matrix by name: classical, scripted, or ``chaser_rN`` / ``prey_rN``."""
    from baselines.policies import KalmanController, OrbitController, PaperController
    from uav_chase_env.games.policies import EvasivePrey, FleePrey, StraightPrey

    fixed = {"paper": PaperController, "kalman": KalmanController, "orbit": OrbitController}
    if name in fixed:
        return fixed[name](cfg)
    if name == "straight":
        return StraightPrey()
    if name == "evasive":
        return EvasivePrey()
    if name == "flee":
        return FleePrey()
    side, r = name.rsplit("_r", 1)
    folder = run / f"round_{int(r):02d}"
    return FrozenModel(folder / f"{side}.zip", folder / f"{side}_vecnormalize.pkl")


# --------------------------------------------------------------------------- training
#: PPO recipe per side: the chase's (``train/hyperparams/ppo.yml`` of the airframe's env), the
#: prey exploring with a wider initial action noise (std 0.61 of its acceleration limit) since
#: an escape is a manoeuvre far from its start policy, not a small correction.
PREY_LOG_STD_INIT = -0.5
CHASE_ENV_IDS = {"hover": "HoverChase-v0", "fixed_wing": "FixedWingChase-v0"}


def ppo_kwargs(side: str, airframe: str) -> dict:
    """PPO constructor kwargs of ``side`` for ``airframe`` (the chase's recipe, see above)."""
    from train.hyperparams import build_algo_kwargs, load_hyperparams

    hp = load_hyperparams("ppo", CHASE_ENV_IDS[airframe])
    kw = build_algo_kwargs(hp, n_actions=3 if side == "chaser" else 2)
    if side == "prey":
        kw["policy_kwargs"] = {**kw.get("policy_kwargs", {}), "log_std_init": PREY_LOG_STD_INIT}
    return kw


def _start_from(side: str, r: int, run: Path, settings: dict) -> tuple[Path, Path] | None:
    """The model and statistics a side's round ``r`` starts from: its own round ``r - 1``
    (iterated best responses refine the last one), round 1's chaser ``--chaser-init`` if given."""
    if r > 1:
        folder = run / f"round_{r - 1:02d}"
        return folder / f"{side}.zip", folder / f"{side}_vecnormalize.pkl"
    init = settings.get("chaser_init")
    if side == "chaser" and init:
        return Path(init) / "model.zip", Path(init) / "vecnormalize.pkl"
    return None


def _recorded_env(folder: Path) -> str | None:
    """The env id a run or exported agent folder records (``None`` if it records none)."""
    try:
        env = rundir.read_config(folder).get("env") if (folder / rundir.CONFIG).is_file() else None
    except ValueError:
        return None
    try:
        airframe_of(env)
    except (ValueError, KeyError, TypeError):
        return None
    return env


def check_start_agents(settings: dict) -> None:
    """Refuse a round-1 start agent (``--chaser-init``) that cannot play its side of the game.

    Called before anything is written: SB3 notices other observation or action shapes only
    when it loads the model into the side's env, after the rounds before it were trained.

    Raises:
        ValueError: naming the flag and folder: a file is missing or corrupt, or the model's
            observation or action shape is not the side's.
    """
    from train.agent import load_files
    from uav_chase_env.games import pursuit_evasion_v0 as pe

    kw = _game_kwargs(settings)
    cfg = pe.batch(1, **kw).cfg
    for side, make, opponent in (("prey", pe.as_prey_env, "paper"), ("chaser", pe.as_chaser_env, "straight")):
        start = _start_from(side, 1, Path(), settings)
        if start is None:
            continue
        flag, folder = f"--{side}-init", start[0].parent
        try:
            model = load_files(*start, {"algo": "ppo"}, folder).model
        except ValueError as e:
            raise ValueError(f"invalid {flag} {folder}: {e}") from None
        recorded = _recorded_env(folder)
        if recorded is not None and airframe_of(recorded) != settings["airframe"]:
            raise ValueError(f"invalid {flag} {folder}: an agent of {recorded} "
                             f"({airframe_of(recorded)}), the game's {side} flies the {settings['airframe']}")
        env = make(_policy(opponent, Path(), cfg), num_games=1, **kw)
        have = (model.observation_space.shape, model.action_space.shape)
        want = (env.single_observation_space.shape, env.single_action_space.shape)
        if have != want:
            raise ValueError(f"invalid {flag} {folder}: its model takes observations of shape {have[0]} and "
                             f"gives actions of shape {have[1]}, the game's {side} {want[0]} and {want[1]} "
                             "(trained with another camera or history_len?)")


def _train(side: str, opponent: str, run: Path, r: int, settings: dict, block: int) -> dict:
    """PPO for ``side`` of round ``r`` against the frozen ``opponent``; saved into its folder.

    The side's ``n_envs`` games are one batched :class:`GameSideVecEnv` (the opponent acts on
    all of them at once); sub-env ``i`` is seeded from :func:`train.common.training_seeds`.

    Returns:
        ``{"timesteps": env steps trained, "wall_seconds": training wall time [s]}``.
    """
    import time

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from train.game_vec import GameSideVecEnv
    from uav_chase_env.games import pursuit_evasion_v0 as pe

    kw = _game_kwargs(settings)
    cfg = pe.batch(1, **kw).cfg  # the chase config the classical controllers are built from
    make = pe.as_prey_env if side == "prey" else pe.as_chaser_env
    n_envs = settings["n_envs"]
    venv = VecMonitor(GameSideVecEnv(make(_policy(opponent, run, cfg), num_games=n_envs, **kw)))
    seeds = training_seeds(settings["seed"], n_envs, block)
    venv.seed(seeds[0])
    start = _start_from(side, r, run, settings)
    if start is None:
        venv = VecNormalize(venv)
        model = PPO("MlpPolicy", venv, seed=seeds[0], device="cpu", verbose=0,
                    **ppo_kwargs(side, settings["airframe"]))
    else:
        venv = VecNormalize.load(str(start[1]), venv)
        venv.training = True
        # A loaded model keeps its saved verbosity and TensorBoard folder: this run logs neither.
        model = PPO.load(str(start[0]), env=venv, device="cpu", seed=seeds[0], verbose=0,
                         tensorboard_log=None)
    t0 = time.perf_counter()
    model.learn(settings["timesteps_per_round"], reset_num_timesteps=True)
    wall = time.perf_counter() - t0
    folder = run / f"round_{r:02d}"
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / f".{side}.zip"
    model.save(str(tmp))
    venv.save(str(folder / f"{side}_vecnormalize.pkl"))
    tmp.rename(folder / f"{side}.zip")  # last: the model's presence marks the step done
    return {"timesteps": int(model.num_timesteps), "wall_seconds": round(wall, 1)}


def _game_kwargs(settings: dict) -> dict:
    return {"airframe": settings["airframe"], "prey_dynamics": settings["prey_dynamics"],
            **settings["env_kwargs"]}


# --------------------------------------------------------------------------- evaluation
def _evaluate(run: Path, settings: dict, rounds: int, results: dict) -> dict:
    """Fill the missing entries of the in-view matrix (``results["in_view"][chaser][prey]``)."""
    from uav_chase_env.games import pursuit_evasion_v0 as pe
    from uav_chase_env.games.evaluate import in_view_fraction

    chasers = classical_chasers(settings["airframe"]) + [f"chaser_r{r}" for r in range(1, rounds + 1)]
    preys = scripted_preys(settings["prey_dynamics"]) + [f"prey_r{r}" for r in range(1, rounds + 1)]
    seeds = [HELDOUT_SEED_START + j for j in range(settings["eval_episodes"])]
    batch = pe.batch(len(seeds), **_game_kwargs(settings))
    matrix = results.setdefault("in_view", {})
    for c in chasers:
        row = matrix.setdefault(c, {})
        for p in preys:
            if p not in row:
                chaser, prey = _policy(c, run, batch.cfg), _policy(p, run, batch.cfg)
                row[p] = in_view_fraction(batch, [chaser], prey, seeds)
                _write_json(run / "results.json", results)
    results.update(chasers=chasers, preys=preys, seeds=[seeds[0], seeds[-1]], rounds=rounds)
    return results


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    tmp.replace(path)


# --------------------------------------------------------------------------- export
#: The files of a shipped pair (``train/pretrained/pursuit_evasion/<airframe>_<prey_dynamics>/``).
PAIR_FILES = ("chaser.zip", "chaser_vecnormalize.pkl", "prey.zip", "prey_vecnormalize.pkl")


def export_pair(run: Path, dest: Path) -> dict:
    """Copy the last round's chaser and prey of ``run`` into ``dest`` as a shipped pair.

    ``dest`` gets :data:`PAIR_FILES`, ``config.yml`` (the run's ``selfplay.yml``, the exported
    ``round``, ``num_chasers: 1`` and each model's training steps and wall time) and
    ``selfplay_results.json`` (the run's round-by-round matrix).

    Returns:
        The written config.
    """
    import shutil

    cfg = yaml.safe_load((run / "selfplay.yml").read_text())
    results = json.loads((run / "results.json").read_text())
    r = int(cfg["rounds"])
    dest.mkdir(parents=True, exist_ok=True)
    for name in PAIR_FILES:
        shutil.copyfile(run / f"round_{r:02d}" / name, dest / name)
    training = results.get("training", {})
    cfg.update(round=r, num_chasers=1, training=training,
               total_timesteps=sum(t["timesteps"] for t in training.values()),
               total_training_seconds=round(sum(t["wall_seconds"] for t in training.values()), 1))
    (dest / "config.yml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    _write_json(dest / "selfplay_results.json", results)
    return cfg


def _is_pair(folder: Path) -> bool:
    """Whether ``folder`` holds a pair :func:`export_pair` wrote (its config names the round)."""
    try:
        cfg = yaml.safe_load((folder / "config.yml").read_text())
    except (OSError, yaml.YAMLError):
        return False
    return isinstance(cfg, dict) and "round" in cfg and "prey_dynamics" in cfg


# --------------------------------------------------------------------------- main
def run(args) -> dict:
    """Train the missing rounds of ``args`` into ``args.out`` and evaluate the matrix."""
    from uav_chase_env.games import pursuit_evasion_v0 as pe

    settings = {"airframe": args.airframe, "prey_dynamics": args.prey_dynamics,
                "timesteps_per_round": args.timesteps_per_round, "seed": args.seed, "n_envs": args.n_envs,
                "eval_episodes": args.eval_episodes, "env_kwargs": parse_env_kwargs(args.env_kwargs),
                "chaser_init": args.chaser_init}
    if args.chaser_init is not None:
        missing = [f for f in ("model.zip", "vecnormalize.pkl") if not (Path(args.chaser_init) / f).is_file()]
        if missing:
            raise ValueError(f"invalid --chaser-init {args.chaser_init}: no {' or '.join(missing)} in it")
    out = Path(args.out)
    check_output_dir(out, "--out")
    # A train.train or train.imitate run, or an exported agent: the rounds would be written beside it.
    if (out / rundir.CONFIG).exists() or (out / rundir.MODEL).exists():
        raise ValueError(f"{out} already holds a run; pick another --out")
    if args.export is not None:
        check_output_dir(args.export, "--export")  # now, not after the training
        dest = Path(args.export)
        if dest.is_dir() and any(dest.iterdir()) and not _is_pair(dest):
            raise ValueError(f"--export {dest}: the folder holds other files (only an earlier exported "
                             "pair is replaced); pick an empty or new folder")
    if settings["env_kwargs"].get("num_chasers", 1) != 1:
        raise ValueError(f"invalid --env-kwargs num_chasers={settings['env_kwargs']['num_chasers']!r}: "
                         "self-play trains one chaser per game")
    saved = out / "selfplay.yml"
    if saved.exists():
        old = yaml.safe_load(saved.read_text())
        diff = [k for k in FIXED_SETTINGS if old.get(k) != settings[k]]
        if diff:
            raise ValueError(f"invalid --out {out}: it is a run with other settings ({', '.join(diff)}); "
                             "resume it with the same settings or pick another folder")
    # Validate the game arguments, then the agent round 1 starts from, before anything is written.
    pe.batch(1, **_game_kwargs(settings))
    check_start_agents(settings)
    make_output_dir(out, "--out")
    saved.write_text(yaml.safe_dump({**settings, "rounds": args.rounds}, sort_keys=False))
    results_path = out / "results.json"
    results = json.loads(results_path.read_text()) if results_path.exists() else {}
    training = results.setdefault("training", {})  # per model: env steps and wall time
    for r in range(1, args.rounds + 1):
        folder = out / f"round_{r:02d}"
        if not (folder / "prey.zip").exists():
            prev = "paper" if r == 1 else f"chaser_r{r - 1}"
            training[f"round_{r:02d}/prey"] = _train("prey", prev, out, r, settings, 2 * (r - 1))
            _write_json(results_path, results)
        if not (folder / "chaser.zip").exists():
            training[f"round_{r:02d}/chaser"] = _train("chaser", f"prey_r{r}", out, r, settings,
                                                       2 * (r - 1) + 1)
            _write_json(results_path, results)
    results = _evaluate(out, settings, args.rounds, results)
    _write_json(results_path, results)
    if args.export is not None:
        export_pair(out, Path(args.export))
    return results


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)

    def body() -> int:
        results = run(args)
        for c in results["chasers"]:
            cells = "  ".join(f"{p}={results['in_view'][c][p]:.3f}" for p in results["preys"])
            print(f"{c:>12}: {cells}")
        return 0

    return one_line_errors(body)


if __name__ == "__main__":
    sys.exit(main())
