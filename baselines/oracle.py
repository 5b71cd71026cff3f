"""A clairvoyant receding-horizon planner: the chaser plan of the oracle reference bound.

Not a policy. It reads the simulator's ground truth (the prey's whole future track, the wind,
the chaser's exact state) through the env it is built for, which no causal policy can, and it
is kept out of :mod:`baselines.registry`. :mod:`baselines.bounds` runs it through the real env
to measure how much in-view time a feasible plan with perfect foresight achieves.

Method. A plan is a sequence of *laws* (feedback rules from the chaser's state and the true
prey track to an action), one per step of a rollout of ``plan_steps`` steps. At every replan the
candidate plans of every sub-env are rolled out together, as NumPy columns, on copies of the
chaser's state with the env's own step (``core.step.advance`` with the env's
``core.params.Params``, wind and buildings: the airframe, the camera, the line of sight and the
loss rule as the env computes them) against the true future prey positions. A plan scores the
number of in-view steps of its rollout (steps after a simulated loss of track, ``n_lost``
consecutive out-of-view steps, and steps beyond the episode's horizon score nothing), minus a
tie-break of its summed ``min(d/r, 2)`` weighted to stay below one in-view step in total
(:data:`TIE_SHARE`; it only orders plans with the same count, preferring the prey nearer the
footprint centre). The best plan is flown for ``replan_seconds`` (its laws applied to the env's
true state, which the rollout predicted exactly), then the planner plans again from where the
chaser is.

Candidate plans: every law alone; every ordered pair of laws switching after each of the
``switch_seconds`` (so "orbit, then sprint when the prey accelerates away" is a plan); and the
previous step's best plan, shifted by one step (so a plan found once is never lost).

Laws (:func:`law_table`), each with the airframe's altitude modes:

* pursuit: the waypoint at the prey's position ``lead`` seconds ahead (:data:`LEADS_S`);
* orbit (fixed wing only): the vector field of :class:`baselines.policies.OrbitController`
  about the prey ``ORBIT_LEAD_S`` ahead, radius ``f x`` the minimum turn radius for ``f`` in
  :data:`ORBIT_RADIUS_FACTORS`, either sense, at the prey's speed clipped to the airspeed range;
* hardest turn (fixed wing only), left or right: the waypoint abeam at minimum speed, so the
  autopilot turns at its rate limit with the tightest radius (loops and S-turns behind a slow
  prey are sequences of these and pursuit).

(Straight flight in fixed compass directions was tried as a further law: it did not improve the
fixed-wing bound and doubled the cost.)

Altitude modes: the fixed wing climbs (its vertical channel does not interact with the planar
one, and a larger footprint only helps); the hover chaser shares one 3-D acceleration budget
between its axes, so it may also climb gently (set point ``CLIMB_STEP_M`` above its altitude)
or hold its altitude.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uav_chase_env.core import sim, step
from uav_chase_env.core.ops import NUMPY

#: The gimbal's state in a rollout: the planner flies the nadir or body camera only.
_NO_GIMBAL = (0.0, 0.0, 0.0, 0.0)
#: Pursuit leads [s]: aim at where the prey will be this much later.
LEADS_S = (0.0, 1.0, 2.0)
#: Orbit radii in units of the minimum turn radius ``speed_min^2 / accel_max``.
ORBIT_RADIUS_FACTORS = (1.0, 1.3)
#: How far ahead the orbit centre is taken on the prey's track [s].
ORBIT_LEAD_S = 1.0
#: Gain of the orbit's vector field (turns toward the circle by ``atan(k (d - R) / R)``).
ORBIT_GAIN = 1.0
#: Altitude set point above the current altitude in the gentle-climb mode [m].
CLIMB_STEP_M = 0.25
#: Default switch times [s] of the two-law plans.
SWITCH_SECONDS = (2.0, 6.0)
#: Largest total tie-break of a rollout, in in-view steps (< 1: never outweighs one step).
TIE_SHARE = 0.5
#: Cap of the d/r tie-break per step.
TIE_CAP = 2.0
#: Default rollout length [s]: long enough to see a slow phase of the prey coming (a fixed
#: wing needs many seconds to set up a loiter pattern).
DEFAULT_PLAN_SECONDS = 20.0
#: Default time between replans [s].
DEFAULT_REPLAN_SECONDS = 0.5

_PURSUIT, _ORBIT, _TURN = 0, 1, 2
_CLIMB, _GENTLE, _HOLD = 0, 1, 2


def law_table(fixed_wing: bool) -> dict[str, np.ndarray]:
    """The laws as columns of length ``M`` (see the module docstring).

    Returns:
        ``kind`` (pursuit 0, orbit 1, turn 2), ``lead_s`` [s], ``radius_factor``, ``sense``
        (+1 counter-clockwise, for orbits and turns) and ``alt_mode`` (climb 0, gentle 1,
        hold 2).
    """
    planar = [(_PURSUIT, lead, 0.0, 0.0) for lead in LEADS_S]
    if fixed_wing:
        planar += [(_ORBIT, ORBIT_LEAD_S, f, sense)
                   for f in ORBIT_RADIUS_FACTORS for sense in (1.0, -1.0)]
        planar += [(_TURN, 0.0, 0.0, sense) for sense in (1.0, -1.0)]
    modes = (_CLIMB,) if fixed_wing else (_CLIMB, _GENTLE, _HOLD)
    rows = [(*law, mode) for mode in modes for law in planar]
    names = ("kind", "lead_s", "radius_factor", "sense", "alt_mode")
    return dict(zip(names, np.array(rows, dtype=np.float64).T, strict=True))


def plan_sequences(n_laws: int, plan_steps: int, switch_steps: tuple[int, ...]) -> np.ndarray:
    """Law index per rollout step of the fixed candidate plans, ``(C, plan_steps)`` int.

    Every law alone, then every ordered pair of distinct laws switching at each switch step
    (switch steps at or beyond the rollout are dropped).
    """
    seqs = [np.full(plan_steps, i) for i in range(n_laws)]
    for s in sorted({k for k in switch_steps if 0 < k < plan_steps}):
        for i in range(n_laws):
            for j in range(n_laws):
                if i != j:
                    seqs.append(np.r_[np.full(s, i), np.full(plan_steps - s, j)])
    return np.array(seqs, dtype=np.int64)


def _check_seconds(name: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise ValueError(f"invalid {name}={v!r}: must be a number > 0")
    return float(v)


class OraclePlanner:
    """Clairvoyant receding-horizon planner over a project vector env (see the module docstring).

    It has the ``predict`` interface of the policies so that ``baselines.evaluate.run_episodes``
    can run it, but it ignores the observation: it reads the env's state.

    Args:
        env: a ``UAVChaseVectorEnv`` (or a wrapper of one) with the NumPy backend, an exogenous
            prey (not ``scenario="evasive"`` or ``"controlled"``, whose future depends on the
            chaser or on a prey agent) and a nadir or body camera (not ``camera="gimbal"``,
            whose aim the planner does not choose).
        plan_seconds: rollout length [s] (> 0).
        replan_seconds: time between replans [s] (> 0; at most the rollout length).
        switch_seconds: switch times [s] of the two-law plans (each > 0).

    Raises:
        ValueError: evasive or controlled prey, a gimbal, compiled backend, or a bad
            ``plan_seconds`` / ``replan_seconds`` / ``switch_seconds``.
    """

    def __init__(self, env: Any, plan_seconds: float = DEFAULT_PLAN_SECONDS,
                 replan_seconds: float = DEFAULT_REPLAN_SECONDS,
                 switch_seconds: tuple[float, ...] = SWITCH_SECONDS) -> None:
        u = env.unwrapped
        cfg = u.config
        if cfg.scenario in ("evasive", "controlled"):
            raise ValueError(f"scenario {cfg.scenario!r} cannot be planned against: the prey reacts to "
                             "the chaser or is an agent, so its future track is not fixed")
        if cfg.camera == "gimbal":
            raise ValueError("camera='gimbal' is not supported by the oracle: it plans the 3-entry "
                             "waypoint action of the nadir or body camera and cannot point a gimbal")
        if cfg.resolved_backend != "numpy":
            raise ValueError(f"backend={cfg.backend!r}: the oracle plans on the NumPy state; use "
                             "backend='numpy'")
        plan_seconds = _check_seconds("plan_seconds", plan_seconds)
        replan_seconds = _check_seconds("replan_seconds", replan_seconds)
        switch_seconds = tuple(_check_seconds("switch_seconds", v) for v in switch_seconds)
        if replan_seconds > plan_seconds:
            raise ValueError(f"invalid replan_seconds={replan_seconds!r}: must be at most "
                             f"plan_seconds={plan_seconds!r}")
        self._env = u
        self.model = m = sim.Model(cfg)
        self.plan_steps = max(1, int(round(plan_seconds / cfg.dt)))
        self.replan_steps = min(self.plan_steps, max(1, int(round(replan_seconds / cfg.dt))))
        self._since_plan = 0
        self.laws = law_table(m.fixed_wing)
        self.n_laws = self.laws["kind"].shape[0]
        self.switch_seconds = switch_seconds
        switch = tuple(int(round(s / cfg.dt)) for s in switch_seconds)
        self.sequences = plan_sequences(self.n_laws, self.plan_steps, switch)
        self.n_candidates = self.sequences.shape[0] + 1  # + the previous best plan, shifted
        self._lead = np.rint(self.laws["lead_s"] / cfg.dt).astype(np.int64)
        r_min = cfg.speed_min**2 / cfg.accel_max
        law = self.laws
        self._params = np.stack([law["kind"], law["lead_s"], law["radius_factor"] * r_min,
                                 law["sense"], law["alt_mode"]], -1)
        self._tie_weight = TIE_SHARE / (TIE_CAP * self.plan_steps)
        self._tracks: np.ndarray | None = None
        self._flat_pos = self._flat_vel = np.zeros((0, 2))  # (N L, 2) tracks, velocities
        self._best: np.ndarray | None = None  # (N, plan_steps) law indices of the last plan
        #: In-view steps the rollouts of the last chosen plans predict, ``(N,)``: flown to
        #: their end, the env delivers exactly these (the rollout is the env's own model).
        self.predicted_in_view = np.zeros(0, dtype=np.int64)

    def reset(self, n: int) -> None:
        """Forget the cached prey tracks and plans (the evaluator calls it before a batch)."""
        self._tracks = self._best = None

    def _refresh(self, starts: np.ndarray) -> None:
        s, m = self._env.state, self.model
        if self._tracks is None or self._tracks.shape[0] != s.n:
            self._tracks = np.zeros((s.n, m.L, 2))
            self._best = np.zeros((s.n, self.plan_steps), dtype=np.int64)
            starts = np.ones(s.n, dtype=bool)
        for i in np.flatnonzero(starts).tolist():
            self._tracks[i] = sim.full_track(s, m, i)
            self._best[i] = 0
        self._flat_pos = self._tracks.reshape(-1, 2)
        # The prey's velocity over the step that ends at sample i (sample 0: zero).
        vel = np.zeros_like(self._tracks)
        vel[:, 1:] = np.diff(self._tracks, axis=1) / m.dt
        self._flat_vel = vel.reshape(-1, 2)

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, None]:
        """The planned actions ``(N, 3)`` for the env's current state (``obs`` is ignored)."""
        s = self._env.state
        starts = np.ones(s.n, dtype=bool) if episode_start is None else np.asarray(episode_start, bool)
        self._refresh(starts)
        if starts.any() or self._since_plan >= self.replan_steps:
            self._since_plan = 1
            return self.plan(), None
        # Fly on the current plan: its next law on the true state.
        self._best = np.concatenate([self._best[:, 1:], self._best[:, -1:]], axis=1)
        self._since_plan += 1
        i_next = np.minimum(self.model.P + s.t + 1, self.model.L - 1)
        a = self._actions(self._best[:, 0], s.chaser_pos[:, 0], s.chaser_pos[:, 1],
                          s.chaser_pos[:, 2], s.fw_heading, i_next, np.arange(s.n) * self.model.L)
        return np.stack(a, -1), None

    def _actions(self, law, px, py, pz, heading, i_next, base):
        """The actions ``(ax, ay, az)`` of laws ``law`` (one per column) in the given state.

        ``i_next``: the prey sample after this step; ``base``: each column's sub-env times
        ``L`` (the offset of its track in the flattened tables).
        """
        m, p = self.model, self.model.params
        prm = self._params[law]  # (columns, 5): one gather instead of one per field
        kind, sense = prm[:, 0], prm[:, 3]
        target = self._flat_pos[base + np.minimum(i_next + self._lead[law], m.L - 1)]
        # Pursuit: the waypoint on the (future) prey.
        ex, ey = target[:, 0] - px, target[:, 1] - py
        ax, ay = ex / p.max_offset, ey / p.max_offset
        if m.fixed_wing:
            # Orbit: OrbitController's vector field about the target, with the true prey speed.
            d = np.hypot(ex, ey)
            inv = 1.0 / np.maximum(d, 1e-6)
            ur_x, ur_y = np.where(d > 1e-6, -ex * inv, 1.0), np.where(d > 1e-6, -ey * inv, 0.0)
            radius = prm[:, 2]
            x = ORBIT_GAIN * (d - radius) / np.maximum(radius, 1e-6)
            c = 1.0 / np.sqrt(1.0 + x * x)  # cos(atan x); sin(atan x) = x cos(atan x)
            dir_x = c * (-sense * ur_y - x * ur_x)
            dir_y = c * (sense * ur_x - x * ur_y)
            v_prey = self._flat_vel[base + i_next]
            speed = np.clip(np.hypot(v_prey[:, 0], v_prey[:, 1]), p.v_min, p.v_max)
            reach = m.cfg.tau_x * speed / p.max_offset  # the autopilot then flies at `speed`
            orbit = kind == _ORBIT
            ax = np.where(orbit, reach * dir_x, ax)
            ay = np.where(orbit, reach * dir_y, ay)
            # Turn: abeam (no along-track error: minimum speed), at the rate limit.
            turn = kind == _TURN
            abeam = sense * (m.cfg.tau_x * p.v_min / p.max_offset)
            ax = np.where(turn, -abeam * np.sin(heading), ax)
            ay = np.where(turn, abeam * np.cos(heading), ay)
        mode = prm[:, 4]
        z_set = np.where(mode == _CLIMB, p.z_hi, np.where(mode == _GENTLE, pz + CLIMB_STEP_M, pz))
        az = (z_set - p.mid_band) / p.half_band
        return tuple(np.clip(a, -1.0, 1.0) for a in (ax, ay, az))

    def plan(self) -> np.ndarray:
        """Roll all candidate plans out from the current state; the best first action per sub-env.

        The best plans (law per step, the first for the current step) are kept for the steps
        until the next replan.
        """
        s, m, p = self._env.state, self.model, self.model.params
        n, H = s.n, self.plan_steps
        shifted = np.concatenate([self._best[:, 1:], self._best[:, -1:]], axis=1)  # (N, H)
        seqs = np.concatenate([np.broadcast_to(self.sequences, (n,) + self.sequences.shape),
                               shifted[:, None]], axis=1)  # (N, C, H)
        c = seqs.shape[1]
        seqs = seqs.reshape(n * c, H)

        def rep(x):  # (N,) -> (N*C,), sub-env-major
            return np.repeat(np.asarray(x, dtype=np.float64), c)

        row = np.repeat(np.arange(n), c)
        base = row * m.L
        px, py, pz = (rep(s.chaser_pos[:, k]) for k in range(3))
        vx, vy, vz = (rep(s.chaser_vel[:, k]) for k in range(3))
        fw = (rep(s.fw_speed), rep(s.fw_heading), rep(s.fw_trig[:, 0]), rep(s.fw_trig[:, 1]))
        heading = fw[1]
        heights = tuple(s.heights[row].T)  # (the boxes' heights per column; none without buildings)
        t0 = np.repeat(s.t, c)
        oov = rep(s.oov)
        ep_len = np.repeat(s.ep_len, c)
        alive = np.ones(n * c, dtype=bool)
        count = np.zeros(n * c)
        tie = np.zeros(n * c)
        first_action = None
        for h in range(H):
            i_next = np.minimum(m.P + t0 + 1 + h, m.L - 1)  # prey sample after this step
            ax, ay, az = self._actions(seqs[:, h], px, py, pz, heading, i_next, base)
            if first_action is None:
                first_action = np.stack([ax, ay, az], -1)
            a = (ax, ay, az)
            wind = (0.0, 0.0)
            if s.wind is not None:
                w = s.wind[row, np.minimum(t0 + h, m.K)]
                wind = (w[:, 0], w[:, 1])
            q = self._flat_pos[base + i_next]
            # The env's own step (core.step.advance): waypoint, airframe, camera, line of sight
            # and loss rule as the env computes them (a gimbal, whose aim this planner does not
            # choose, is refused at construction; the last action only enters the reward).
            o = step.advance(NUMPY, p, t0 + h, ep_len, a, a, (px, py, pz), (vx, vy, vz), fw, None,
                             (q[:, 0], q[:, 1], None, None), (0.0, 0.0), wind, oov, None, _NO_GIMBAL,
                             (0.0, 0.0), heights)
            (px, py, pz), (vx, vy, vz), fw, oov = o.pos, o.vel, o.fw, o.oov
            heading = fw[1]
            alive &= t0 + 1 + h <= ep_len
            count += alive & o.visible
            tie += np.where(alive, np.minimum(o.d / o.r, TIE_CAP), 0.0)
            alive &= ~o.terminated
        score = (count - self._tie_weight * tie).reshape(n, c)
        best = np.argmax(score, axis=1)
        self._best = seqs.reshape(n, c, H)[np.arange(n), best].copy()
        self.predicted_in_view = count.reshape(n, c)[np.arange(n), best].astype(np.int64)
        return first_action.reshape(n, c, 3)[np.arange(n), best]
