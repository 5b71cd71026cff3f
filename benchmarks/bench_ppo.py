"""Fraction of PPO training wall time spent stepping the env through the SB3 adapter.

Usage::

    python benchmarks/bench_ppo.py [--env HoverChase-v0] [--n-envs 32] [--timesteps 65536]
        [--vec-env native|dummy|subproc] [--net 64 64] [--threads 1] [--init RUN_DIR]
        [--backend auto|numpy|numba]

Trains PPO with the hover hyperparameters of ``train/hyperparams/ppo.yml`` (network from
``--net``) behind ``VecMonitor`` + ``VecNormalize`` exactly as ``train.train`` does, and times
every ``step_wait`` of the innermost vec env (for the native adapter its own counter; for the
SB3 fallbacks a wrapper). Prints one line per run and a JSON summary; the target is an env share
below 10 % for the native adapter.

The env share depends on how often episodes end: a reset costs about as much as a few batched
steps, and a fresh policy loses the prey within a few seconds. ``--init RUN_DIR`` continues
training a trained agent (its model, network and VecNormalize statistics) so the measurement is
that of a training run in its steady state (episodes of the full 400 steps). The mean episode
length is reported with the fraction. ``--backend`` picks the env's backend (default ``auto``,
what users get: the compiled path where Numba imports).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnvWrapper, VecMonitor, VecNormalize

from baselines.cli import ArgumentParser
from train.hyperparams import build_algo_kwargs, load_hyperparams
from train.vec_adapter import make_vec_env


class _Timed(VecEnvWrapper):
    """Times ``step_wait`` of the wrapped vec env (for SB3's Dummy/Subproc fallbacks)."""

    def __init__(self, venv) -> None:
        super().__init__(venv)
        self.step_seconds = 0.0

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        t0 = time.perf_counter()
        out = self.venv.step_wait()
        self.step_seconds += time.perf_counter() - t0
        return out


def bench(env: str, n_envs: int, timesteps: int, kind: str, net: list[int], seed: int = 0,
          init: str | None = None, backend: str = "auto") -> dict:
    hp = load_hyperparams("ppo", env)
    hp.pop("env_mix", None)  # one setting: the default env
    inner = make_vec_env(env, n_envs, seed=seed, kind=kind, env_kwargs={"backend": backend})
    timed = inner if kind == "native" else _Timed(inner)
    monitor = VecMonitor(timed)
    if init is not None:
        venv = VecNormalize.load(str(Path(init) / "vecnormalize.pkl"), monitor)
        model = PPO.load(Path(init) / "model.zip", env=venv, device="cpu", tensorboard_log=None, verbose=0)
        net = list(model.policy_kwargs.get("net_arch", net))
    else:
        venv = VecNormalize(monitor, gamma=hp.get("gamma", 0.99))
        kwargs = build_algo_kwargs(hp)
        kwargs["policy_kwargs"] = dict(kwargs.get("policy_kwargs") or {}, net_arch=net)
        model = PPO(hp.get("policy", "MlpPolicy"), venv, seed=seed, device="cpu", **kwargs)
    t0 = time.perf_counter()
    model.learn(total_timesteps=timesteps, reset_num_timesteps=True)
    wall = time.perf_counter() - t0
    env_s = timed.step_seconds
    lengths = [ep["l"] for ep in model.ep_info_buffer]
    venv.close()
    return {"env": env, "backend": backend, "vec_env": kind, "n_envs": n_envs,
            "timesteps": int(model.num_timesteps),
            "n_steps": model.n_steps, "net": net, "init": init, "wall_s": round(wall, 2),
            "env_step_s": round(env_s, 3), "env_fraction": round(env_s / wall, 4),
            "steps_per_s": round(model.num_timesteps / wall),
            "mean_episode_length": round(float(np.mean(lengths)), 1) if lengths else None}


def main() -> None:
    p = ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="HoverChase-v0")
    p.add_argument("--n-envs", type=int, default=32)
    p.add_argument("--timesteps", type=int, default=65_536)
    p.add_argument("--vec-env", nargs="+", default=["native"], choices=["native", "dummy", "subproc"])
    p.add_argument("--net", type=int, nargs="+", default=[64, 64])
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--init", help="continue training this run folder's agent (steady-state measurement)")
    p.add_argument("--backend", default="auto", choices=["auto", "numpy", "numba"],
                   help="the env's backend (default auto: what users get)")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    results = []
    for kind in args.vec_env:
        r = bench(args.env, args.n_envs, args.timesteps, kind, args.net, init=args.init,
                  backend=args.backend)
        results.append(r)
        print(f"{kind:8s} {args.backend:5s} n_envs={r['n_envs']} {r['timesteps']} steps "
              f"in {r['wall_s']:.1f} s "
              f"({r['steps_per_s']} steps/s): env stepping {r['env_step_s']:.2f} s = "
              f"{100 * r['env_fraction']:.1f}% of training time "
              f"(mean episode length {r['mean_episode_length']})")
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
