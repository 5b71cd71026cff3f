"""Imitation of the clairvoyant planner (DAgger): a PPO network that starts where the oracle flies.

Usage::

    python -m train.imitate --env FixedWingChase-v0 --out runs/imit1 [--iterations 5] \\
        [--episodes 16] [--seed 20000] [--epochs 20] [--beta 0.5] \\
        [--params 'env_mix=[...]' 'policy_kwargs={...}'] [--env-kwargs key=value ...]

then, to improve on it with reinforcement learning (its hyperparameters and statistics carried
over, as for any run)::

    python -m train.train --init-from runs/imit1 --timesteps 3000000 --out runs/imit1_ft

Why. On the fixed wing every controller loses the prey at one of its turns
(``baselines.losses``), and PPO, from scratch or as a residual, never learned to come through
more turns than orbit does. The oracle of ``baselines.bounds`` (:class:`baselines.oracle.OraclePlanner`,
which knows the prey's whole future) comes through twice as many. Its actions are a teacher the
network can learn from by supervised regression, on the same delayed, noisy observations a
policy gets: what a causal policy can copy of the oracle's flying is learned, what needs the
future cannot be.

Method (DAgger, Ross et al. 2011). Iteration 0 flies the oracle and records ``(observation,
oracle action)`` at every step. Each later iteration flies the network trained so far (with
probability ``beta ** k`` per step and sub-env the oracle's action instead) and records the
oracle's action at the states the network reaches, so the network learns to recover from its own
mistakes. After every iteration the network's mean action is fitted to all the records so far
(mean squared error, Adam). Episodes run per ``env_mix`` setting, ``--episodes`` of them each,
on the NumPy backend (the oracle plans on the NumPy state; the observations are the same on
either backend) with seed ``seed + 10000 k + episodes j + e`` for episode ``e`` of setting ``j``
in iteration ``k`` (never the held-out seeds 1000-1049 or the evaluation seeds from 10000 when
``--seed`` is 20000 or more).

With ``--params 'residual={base: orbit, scale: 0.5, observe_base: true}'`` the network is a
residual on that controller (``train.residual``): it is fitted to the correction that turns the
controller's action into the oracle's, ``clip((oracle - base) / scale, -1, 1)``, and flies
``compose(base, network, scale)``.

The network is an SB3 PPO model built from the env's PPO hyperparameters
(``train/hyperparams/ppo.yml``, ``--params`` on top, checked as ``train.train`` checks them) and
saved as a run folder (``model.zip``, ``vecnormalize.pkl`` with the records' observation
statistics, ``config.yml``): ``train.agent``, ``train.compare``, ``train.export`` and
``train.train --init-from`` take it like any run. Its
``config.yml`` records ``imitation: {iterations, episodes, beta, epochs, samples}``. The oracle
reads ground truth in training only; the saved network sees observations alone.

Bad input exits with status 2 and one ``error: ...`` line.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from baselines.cli import (
    ArgumentParser,
    check_output_dir,
    make_output_dir,
    nonnegative_int,
    one_line_errors,
    positive_float,
    positive_int,
)
from train import rundir
from train.common import PARAMS_ENTRY, check_env_kwargs, parse_env_kwargs, resolve_env_id

#: Seeds per iteration: iteration k uses ``seed + SEED_STRIDE k + episodes j + e``.
SEED_STRIDE = 10_000


class _Flyer:
    """A ``predict`` for ``baselines.evaluate.run_episodes``: records the network's input and the
    oracle's action at every step (as a residual on ``base`` if given) and flies the oracle's
    action, or the network's, per sub-env.

    Args:
        oracle: the teacher (:class:`baselines.oracle.OraclePlanner`).
        act: the network, raw network inputs ``(N, D')`` -> outputs in ``[-1, 1]``; ``None``
            flies the oracle alone.
        p_oracle: probability per step and sub-env of flying the oracle's action.
        rng: the draws of that choice.
        base: the residual's controller (``None``: the network is the whole policy).
        scale: the residual scale, a number or one per action entry.
        observe_base: whether the network sees the controller (``train.residual``).
    """

    def __init__(self, oracle, act, p_oracle: float, rng: np.random.Generator, base=None,
                 scale: float | list[float] = 1.0, observe_base: bool = False) -> None:
        self.oracle, self.act, self.p_oracle, self.rng = oracle, act, p_oracle, rng
        self.base, self.scale, self.observe_base = base, scale, observe_base
        self.obs: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []

    def reset(self, n: int) -> None:
        self.oracle.reset(n)
        if self.base is not None and hasattr(self.base, "reset"):
            self.base.reset(n)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        from train.residual import compose, scale_vector, with_view

        teacher, _ = self.oracle.predict(obs, episode_start=episode_start)
        teacher = np.clip(teacher, -1.0, 1.0)
        x = np.asarray(obs, dtype=np.float32)
        if self.base is None:
            label = teacher
        else:
            b, _ = self.base.predict(obs, episode_start=episode_start)
            if self.observe_base:
                x = with_view(x, self.base, b)
            # The residual that flies it; an entry the residual may not move (scale 0) is labelled 0.
            scale = scale_vector(self.scale, teacher.shape[-1])
            label = np.clip(np.divide(teacher - b, scale, out=np.zeros_like(teacher, dtype=np.float64),
                                      where=scale > 0), -1.0, 1.0)
        self.obs.append(x.copy())
        self.labels.append(label.astype(np.float32))
        if self.act is None or self.p_oracle >= 1.0:
            return teacher, None
        own = self.act(x)
        if self.base is not None:
            own = compose(b, own, scale)
        pick = self.rng.random(own.shape[0]) < self.p_oracle
        return np.where(pick[:, None], teacher, own), None


def collect(full_id: str, groups: list[dict[str, Any]], episodes: int, seeds0: int, act, p_oracle: float,
            rng: np.random.Generator, residual: dict[str, Any] | None = None
            ) -> tuple[np.ndarray, np.ndarray, float]:
    """One iteration's records over every setting: network inputs, labels, and the mean
    in-view fraction of the episodes flown (``residual``: a parsed ``train.residual`` setting)."""
    from baselines.evaluate import make_eval_env, run_episodes
    from baselines.oracle import OraclePlanner
    from baselines.registry import make_policy

    xs, ys, views = [], [], []
    for j, kw in enumerate(groups):
        env = make_eval_env(full_id, episodes, {**kw, "backend": "numpy", "threads": 1})
        try:
            extra = {} if residual is None else {"base": make_policy(residual["base"], env),
                                                 "scale": residual["scale"],
                                                 "observe_base": residual["observe_base"]}
            flyer = _Flyer(OraclePlanner(env), act, p_oracle, rng, **extra)
            seeds = [seeds0 + j * episodes + e for e in range(episodes)]
            eps, _ = run_episodes(flyer, env, seeds)
        finally:
            env.close()
        xs.append(np.concatenate(flyer.obs))
        ys.append(np.concatenate(flyer.labels))
        views += [float(np.mean(ep.in_fov)) for ep in eps]
    return np.concatenate(xs), np.concatenate(ys), float(np.mean(views))


def fit(model, xn: np.ndarray, y: np.ndarray, epochs: int, rng: np.random.Generator, lr: float = 1e-3,
        batch: int = 512) -> float:
    """Fit the PPO policy's mean action to ``y`` on normalised inputs ``xn``; returns the last
    epoch's MSE."""
    import torch as th

    pol = model.policy
    params = list(pol.mlp_extractor.policy_net.parameters()) + list(pol.action_net.parameters())
    if not pol.share_features_extractor:
        params += list(pol.pi_features_extractor.parameters())
    opt = th.optim.Adam(params, lr=lr)
    xn = th.as_tensor(xn, dtype=th.float32)
    yt = th.as_tensor(y, dtype=th.float32)
    loss_sum = 0.0
    for _ in range(epochs):
        order = th.as_tensor(rng.permutation(len(xn)))
        loss_sum = 0.0
        for k in range(0, len(xn), batch):
            idx = order[k:k + batch]
            features = pol.extract_features(xn[idx], pol.pi_features_extractor)
            mean_action = pol.action_net(pol.mlp_extractor.forward_actor(features))
            loss = th.mean((mean_action - yt[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            loss_sum += float(loss.detach()) * len(idx)
    return loss_sum / len(xn)


def run(args) -> int:
    import torch as th
    from stable_baselines3.common.vec_env import VecNormalize

    from train.common import algo_class
    from train.hp_check import check_counts, check_hyperparams
    from train.hyperparams import build_algo_kwargs, json_safe, load_hyperparams, normalize_kwargs
    from train.residual import KEY, ResidualVecEnv, parse_residual
    from train.vec_adapter import make_vec_env, mix_groups

    full, _ = resolve_env_id(args.env)
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    check_env_kwargs(full, env_kwargs)
    hp = load_hyperparams("ppo", full)
    hp.update(parse_env_kwargs(args.params, PARAMS_ENTRY))
    # train.train's checks, before anything is built: the saved config must be one it accepts
    # (train.train --init-from fine-tunes with it), and SB3 would only assert on some values.
    check_counts(hp)
    check_hyperparams("ppo", hp)
    residual = parse_residual(hp.get(KEY))
    groups = [{**env_kwargs, **g} for g in mix_groups({}, hp.get("env_mix"))]
    from baselines.bounds import check_oracle_setting

    for g in groups:
        check_env_kwargs(full, g)
        check_oracle_setting(full, g)  # the teacher must fly every setting (no gimbal)
    if args.episodes * len(groups) > SEED_STRIDE:
        raise ValueError(f"invalid --episodes={args.episodes}: {len(groups)} settings x {args.episodes} "
                         f"episodes exceed the {SEED_STRIDE} seeds of an iteration")
    out = Path(args.out)
    check_output_dir(out, "--out")
    if (out / rundir.CONFIG).exists() or (out / rundir.MODEL).exists():
        raise ValueError(f"{out} already holds a run; pick another --out")
    th.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    # A venv only to give the model its spaces and the statistics a home (never stepped here),
    # of the size a fine-tuning run will use.
    n_envs = max(int(hp.get("n_envs", 1)), len(groups))
    venv = make_vec_env(full, n_envs, seed=args.seed, env_kwargs=env_kwargs, kind="native",
                        mix=hp.get("env_mix"))
    if residual is not None:  # as train.train wraps it: the network's spaces
        venv = ResidualVecEnv(venv, residual["base"], residual["scale"], residual["observe_base"])
    nk = normalize_kwargs(hp) or {}
    nk.setdefault("gamma", hp.get("gamma", 0.99))
    venv = VecNormalize(venv, **nk)
    model = algo_class("ppo")(hp.get("policy", "MlpPolicy"), venv, seed=args.seed, device="cpu", verbose=0,
                              **build_algo_kwargs(hp))
    make_output_dir(out, "--out")
    rundir.append_command(out, ["python", "-m", "train.imitate", *args.argv])
    t0 = time.perf_counter()
    xs, ys, history = [], [], []

    def act(obs):  # the network on raw inputs, normalised as the saved statistics will
        xn = venv.normalize_obs(obs).astype(np.float32)
        return np.clip(model.policy.predict(xn, deterministic=True)[0], -1.0, 1.0)

    for k in range(args.iterations):
        p_oracle = args.beta ** k
        x, y, in_view = collect(full, groups, args.episodes, args.seed + SEED_STRIDE * k,
                                None if k == 0 else act, p_oracle, rng, residual)
        xs.append(x)
        ys.append(y)
        data_x, data_y = np.concatenate(xs), np.concatenate(ys)
        # The records' statistics, in the VecNormalize that is saved with the model.
        venv.obs_rms.mean = data_x.mean(0, dtype=np.float64)
        venv.obs_rms.var = data_x.var(0, dtype=np.float64)
        venv.obs_rms.count = float(len(data_x))
        mse = fit(model, venv.normalize_obs(data_x), data_y, args.epochs, rng)
        history.append({"iteration": k, "oracle_share": p_oracle, "in_view": round(in_view, 6),
                        "samples": int(len(data_x)), "mse": round(mse, 6),
                        "seconds": round(time.perf_counter() - t0, 1)})
        print(f"iteration {k}: flown with the oracle's action share {p_oracle:.2f}, in view {in_view:.3f}; "
              f"{len(data_x)} records, fit MSE {mse:.4f} ({history[-1]['seconds']} s)", flush=True)
    model.save(out / rundir.MODEL)
    venv.save(str(out / rundir.VECNORM))
    hp["n_timesteps"] = int(hp.get("n_timesteps", 1))
    rundir.write_yaml(out / rundir.CONFIG, {
        "algo": "ppo", "env": full, "env_kwargs": env_kwargs, "seed": args.seed, "n_envs": n_envs,
        "n_timesteps": hp["n_timesteps"], "timesteps_done": 0, "normalize": True,
        "wall_seconds": round(time.perf_counter() - t0, 1), "hyperparams": json_safe(hp),
        "imitation": {"teacher": "baselines.oracle.OraclePlanner", "iterations": args.iterations,
                      "episodes": args.episodes, "beta": args.beta, "epochs": args.epochs,
                      "samples": int(len(data_x)), "history": history},
        "versions": rundir.versions()})
    print(f"imitation saved in {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m train.imitate", description=__doc__.split("\n")[0])
    p.add_argument("--env", required=True)
    p.add_argument("--out", required=True, help="run folder to create")
    p.add_argument("--iterations", type=positive_int, default=5,
                   help="DAgger iterations (the first flies the oracle)")
    p.add_argument("--episodes", type=positive_int, default=16, help="episodes per setting and iteration")
    p.add_argument("--seed", type=nonnegative_int, default=20_000)
    p.add_argument("--epochs", type=positive_int, default=20, help="passes over the records per fit")
    p.add_argument("--beta", type=positive_float, default=0.5,
                   help="the oracle flies with probability beta**k in iteration k (<= 1)")
    p.add_argument("--params", nargs="*", default=[], metavar="KEY=VALUE", help="PPO hyperparameters")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE")
    args = p.parse_args(argv)
    if args.beta > 1:
        p.error(f"argument --beta: {args.beta!r} must be at most 1")
    args.argv = list(sys.argv[1:] if argv is None else argv)
    return one_line_errors(lambda: run(args))


if __name__ == "__main__":
    sys.exit(main())
