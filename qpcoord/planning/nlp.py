r"""Nonholonomic bases planned with CasADi, one priority level at a time (receding horizon).

All nonholonomic bases of one priority level are planned together as one NLP over ``N`` knots of
step ``h`` (the run's sampling time), multiple shooting with RK4 on the unicycle

.. math::

    \dot x = v \cos\theta,\quad \dot y = v \sin\theta,\quad \dot\theta = \omega .

For every robot ``i`` and knot ``k``:

* bounds :math:`|v| \le v_{max}`, :math:`|\omega| \le \omega_{max}`, the acceleration bounds
  :math:`|v_k - v_{k-1}| \le a_{max} h`, :math:`|\omega_k - \omega_{k-1}| \le \alpha_{max} h`
  (from the present controls), and for skid-steer :math:`|v \pm \omega B/2| \le v_w`;
* the world's walls as bounds on :math:`(x, y)`;
* clearance :math:`|p_{ik} - o_{jk}|^2 \ge (r_i + r_j + m)^2` to every disc slot ``j``: the
  time-indexed trajectories of higher levels (their plans, or what a chord-following robot is
  predicted to do) and static discs, and the same constraint between the level's robots;
  the margin ``m`` covers the motion between knots;
* clearance :math:`|p_{ik} - c_e(p_{ik})|^2 \ge (r_i + m)^2` to every edge slot ``e``, a
  static polygon's edge ``a_e b_e`` with :math:`c_e(p) = a_e + \mathrm{clamp}_{[0,1]}
  ((p - a_e)\cdot(b_e - a_e) / |b_e - a_e|^2)(b_e - a_e)` its closest point (a function of ``p``
  with a continuous gradient). Knots are at most :math:`v_{max} h < 2 (r_i + m)` apart, so a
  plan whose knots all keep off the edges cannot step through one into the polygon;
* cost :math:`\sum_k w_{ref} |p_{ik} - c_{ik}|^2 + w_{\Delta v} \Delta v_k^2 +
  w_{\Delta\omega} \Delta\omega_k^2 + w_{goal} |p_{iN} - c_{iN}|^2 +
  w_\theta (1 - \cos(\theta_{iN} - \theta_{goal}))`, where :math:`c_{ik}` is the robot's elastic
  chord traversed at a nominal speed (its reference path) and the heading term is on when the
  goal is within the horizon.

Only obstacles within reach of the horizon take slots
(:meth:`~qpcoord.planning.problem.Obstacles.reachable`: what the robots' top speeds can bring
them to); a planner with too few slots for them is rebuilt with twice as many, up to
``max_obstacle_slots`` and ``max_edge_slots``, beyond which the farthest are left out and
counted in ``planner_obstacles_dropped``.

Each solver is built once per shape (models of the level, ``N``, obstacle slots), with
``expand=True`` and parameters for everything that changes; a replan starts from the previous
primal-dual solution shifted by the time elapsed (every constraint row's multiplier moves to
the row of the same constraint that many knots later), with a small initial barrier, and is
retried from a cold start if it does not converge in ``WARM_MAX_ITER`` iterations. IPOPT is
bounded by iterations only (``max_iter`` cold, ``WARM_MAX_ITER`` warm), never by CPU or wall
time, so the plan does not depend on the machine's speed or load. IPOPT failure never raises:
the caller keeps its last plan (or stops the robot) and counts the failure.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from qpcoord.geometry import Array
from qpcoord.motion.plan import Plan
from qpcoord.planning.problem import Obstacles, PlannerSettings, bucket
from qpcoord.planning.unicycle import rk4_step
from qpcoord.robots.model import Drive, RobotModel

#: Iterations a warm-started replan gets before it is retried from a cold start.
WARM_MAX_ITER = 30


def ipopt_options(settings: PlannerSettings, *, warm: bool) -> dict[str, Any]:
    """IPOPT's options: bounded by iterations only, never by CPU or wall time, so a plan is the
    same on any machine and under any load. A warm start
    begins from the shifted primal-dual solution with a small barrier."""
    options: dict[str, Any] = {
        "expand": True,
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": settings.max_iter,
        "ipopt.tol": 1e-6,
        "ipopt.acceptable_tol": 1e-4,
    }
    if warm:
        options |= {
            "ipopt.warm_start_init_point": "yes",
            "ipopt.mu_init": 1e-3,
            "ipopt.warm_start_bound_push": 1e-3,
            "ipopt.warm_start_mult_bound_push": 1e-3,
            "ipopt.max_iter": WARM_MAX_ITER,
        }
    return options


@dataclass
class SolveStats:
    success: bool
    status: str
    iterations: int
    wall_ms: float
    #: Obstacles within reach of the horizon left out for want of slots.
    dropped: int = 0


@dataclass
class LevelPlanner:
    """The NLP of one priority level's nonholonomic bases, built once and re-solved."""

    models: tuple[RobotModel, ...]
    step_s: float
    bounds: Array
    settings: PlannerSettings = field(default_factory=PlannerSettings)
    #: Disc and edge slots (grown by :meth:`solve` when more obstacles are within reach).
    slots: int = 0
    edge_slots: int = 0
    _previous: Array | None = field(default=None, init=False)
    _previous_t0: float = field(default=0.0, init=False)

    def __post_init__(self) -> None:
        self.slots = self.slots or self.settings.obstacle_slots
        self.edge_slots = self.edge_slots or self.settings.edge_slots
        self._build()

    @property
    def robots(self) -> int:
        return len(self.models)

    def _build(self) -> None:
        N, K, R, h = self.settings.knots, self.slots, self.robots, self.step_s
        E = self.edge_slots
        s = self.settings
        rk4 = rk4_step(h)

        X = [ca.SX.sym(f"X{i}", 3, N + 1) for i in range(R)]
        U = [ca.SX.sym(f"U{i}", 2, N) for i in range(R)]
        x0 = ca.SX.sym("x0", 3, R)
        u0 = ca.SX.sym("u0", 2, R)
        ref = [ca.SX.sym(f"ref{i}", 2, N + 1) for i in range(R)]
        heading = ca.SX.sym("heading", 2, R)  # goal heading, weight switch
        obs = [ca.SX.sym(f"obs{k}", 2, N + 1) for k in range(K)]
        obs_r = ca.SX.sym("obs_r", K)
        edges = [ca.SX.sym(f"edge{e}", 4) for e in range(E)]  # a_x, a_y, b_x, b_y

        cost: Any = 0
        g: list[Any] = []
        lbg: list[float] = []
        ubg: list[float] = []

        g_keys: list[tuple[Any, int, int]] = []

        def add(expr: Any, lo: float, hi: float, group: Any, knots: Any) -> None:
            """Constraint rows, keyed by (group, knot, position) for shifting their duals."""
            g.append(expr)
            n = int(expr.numel())
            lbg.extend([lo] * n)
            ubg.extend([hi] * n)
            ks = np.broadcast_to(np.asarray(knots), (n,))
            g_keys.extend((group, int(k), p) for p, k in enumerate(ks))

        lbw: list[float] = []
        ubw: list[float] = []
        xmin, ymin, xmax, ymax = (float(b) for b in self.bounds)
        for i, m in enumerate(self.models):
            r = m.radius_m
            add(X[i][:, 0] - x0[:, i], 0.0, 0.0, ("x0", i), -1)
            for k in range(N):
                add(X[i][:, k + 1] - rk4(X[i][:, k], U[i][:, k]), 0.0, 0.0, ("dyn", i), k)
            prev = ca.horzcat(u0[:, i], U[i][:, :-1])
            dU = U[i] - prev
            steps = np.arange(N)
            add(dU[0, :].T, -m.a_max_mps2 * h, m.a_max_mps2 * h, ("dv", i), steps)
            add(dU[1, :].T, -m.alpha_max_radps2 * h, m.alpha_max_radps2 * h, ("dw", i), steps)
            if m.drive is Drive.SKID_STEER and np.isfinite(m.wheel_speed_max_mps):
                half = m.track_m / 2.0
                v_w = m.wheel_speed_max_mps
                add((U[i][0, :] + half * U[i][1, :]).T, -v_w, v_w, ("right", i), steps)
                add((U[i][0, :] - half * U[i][1, :]).T, -v_w, v_w, ("left", i), steps)
            for k in range(1, N + 1):
                p = X[i][:2, k]
                for j in range(K):
                    d = p - obs[j][:, k]
                    gap = ca.dot(d, d) - (r + obs_r[j] + s.margin_m) ** 2
                    add(gap, 0.0, ca.inf, ("obs", i, j), k)
                for e in range(E):
                    a, ab = edges[e][:2], edges[e][2:] - edges[e][:2]
                    t = ca.fmin(ca.fmax(ca.dot(p - a, ab) / (ca.dot(ab, ab) + 1e-12), 0.0), 1.0)
                    d = p - (a + t * ab)
                    gap = ca.dot(d, d) - (r + s.margin_m) ** 2
                    add(gap, 0.0, ca.inf, ("edge", i, e), k)
            pos = X[i][:2, :]
            cost += s.w_ref * ca.sumsqr(pos[:, 1:] - ref[i][:, 1:])
            cost += s.w_goal * ca.sumsqr(pos[:, N] - ref[i][:, N])
            cost += s.w_dv * ca.sumsqr(dU[0, :]) + s.w_dw * ca.sumsqr(dU[1, :])
            cost += heading[1, i] * s.w_heading * (1 - ca.cos(X[i][2, N] - heading[0, i]))
            lbw += [xmin + r, ymin + r, -ca.inf] * (N + 1)
            ubw += [xmax - r, ymax - r, ca.inf] * (N + 1)
            lbw += [-m.v_max_mps, -m.omega_max_radps] * N
            ubw += [m.v_max_mps, m.omega_max_radps] * N
        for i in range(R):
            for j in range(i + 1, R):
                rr = self.models[i].radius_m + self.models[j].radius_m + s.margin_m
                for k in range(1, N + 1):
                    d = X[i][:2, k] - X[j][:2, k]
                    add(ca.dot(d, d) - rr**2, 0.0, ca.inf, ("pair", i, j), k)

        w = ca.vertcat(*[ca.vertcat(ca.vec(X[i]), ca.vec(U[i])) for i in range(R)])
        p = ca.vertcat(
            ca.vec(x0), ca.vec(u0), *[ca.vec(r_) for r_ in ref], ca.vec(heading),
            *[ca.vec(o) for o in obs], obs_r, *edges,
        )  # fmt: skip
        problem = {"x": w, "f": cost, "g": ca.vertcat(*g), "p": p}
        self._cold = ca.nlpsol("level", "ipopt", problem, ipopt_options(s, warm=False))
        # Replans start from the shifted previous primal-dual solution, near the optimum.
        # A warm solve that does not converge quickly is retried cold (see solve).
        self._warm = ca.nlpsol("level_warm", "ipopt", problem, ipopt_options(s, warm=True))
        self._lbw, self._ubw = np.array(lbw), np.array(ubw)
        self._lbg, self._ubg = np.array(lbg), np.array(ubg)
        self._n_per_robot = 3 * (N + 1) + 2 * N
        x_keys = [
            (("X" if c < 3 * (N + 1) else "U", i), k, p)
            for i in range(R)
            for c, (k, p) in enumerate(
                [(k, p) for k in range(N + 1) for p in range(3)]
                + [(k, p) for k in range(N) for p in range(2)]
            )
        ]
        self._keys = {"g": g_keys, "x": x_keys}
        self._shift_maps: dict[tuple[str, int], Array] = {}
        self._duals: tuple[Array, Array] | None = None

    def _fit(self, discs: int, edges: int) -> None:
        """Rebuild with more slots if ``discs`` or ``edges`` do not fit (never fewer: the warm
        start of a planner is worth more than a smaller NLP)."""
        s = self.settings
        slots = max(self.slots, bucket(discs, s.obstacle_slots, s.max_obstacle_slots))
        edge_slots = max(self.edge_slots, bucket(edges, s.edge_slots, s.max_edge_slots))
        if (slots, edge_slots) != (self.slots, self.edge_slots):
            self.slots, self.edge_slots = slots, edge_slots
            self._previous = self._duals = None
            self._build()

    def _shift_map(self, which: str, shift: int) -> Array:
        """Index of the row ``shift`` knots later in the same group (its last row if none)."""
        key = (which, shift)
        if key not in self._shift_maps:
            keys = self._keys[which]
            where: dict[tuple[Any, int, int], int] = {k: n for n, k in enumerate(keys)}
            last: dict[tuple[Any, int], int] = {}
            for n, (group, _, pos) in enumerate(keys):
                last[(group, pos)] = n
            self._shift_maps[key] = np.array(
                [
                    n if knot < 0 else where.get((group, knot + shift, pos), last[(group, pos)])
                    for n, (group, knot, pos) in enumerate(keys)
                ]
            )
        return self._shift_maps[key]

    def _unpack(self, w: Array) -> list[tuple[Array, Array]]:
        N = self.settings.knots
        out = []
        for i in range(self.robots):
            block = w[i * self._n_per_robot : (i + 1) * self._n_per_robot]
            X = block[: 3 * (N + 1)].reshape(N + 1, 3)
            U = block[3 * (N + 1) :].reshape(N, 2)
            out.append((X, U))
        return out

    def _initial_guess(
        self, t0: float, x0: Array, refs: Array
    ) -> tuple[Array, tuple[Array, Array] | None]:
        """The shifted previous solution and its shifted duals, or a guess from the references."""
        N = self.settings.knots
        if self._previous is not None and self._duals is not None:
            shift = round((t0 - self._previous_t0) / self.step_s)
            if 0 <= shift < N:
                lam_x = self._duals[0][self._shift_map("x", shift)]
                lam_g = self._duals[1][self._shift_map("g", shift)]
                parts = []
                for (X, U), start in zip(self._unpack(self._previous), x0, strict=True):
                    Xs = np.vstack([X[shift:], np.repeat(X[-1:], shift, axis=0)])
                    Us = np.vstack([U[shift:], np.zeros((shift, 2))])
                    Xs[0] = start
                    parts.append(np.concatenate([Xs.ravel(), Us.ravel()]))
                return np.concatenate(parts), (lam_x, lam_g)
        parts = []
        for start, ref in zip(x0, refs, strict=True):
            d = np.diff(ref, axis=0)
            theta = np.where(
                np.linalg.norm(d, axis=1) > 1e-6, np.arctan2(d[:, 1], d[:, 0]), start[2]
            )
            theta = np.unwrap(np.concatenate([[start[2]], theta]))
            X = np.column_stack([ref, theta])
            X[0] = start
            v = np.linalg.norm(d, axis=1) / self.step_s
            U = np.column_stack([v, np.diff(theta) / self.step_s])
            parts.append(np.concatenate([X.ravel(), U.ravel()]))
        return np.concatenate(parts), None

    def solve(
        self,
        t0_s: float,
        states: Array,
        controls: Array,
        refs: Array,
        goal_headings: Array,
        heading_on: Array,
        obstacles: Obstacles,
    ) -> tuple[list[Plan] | None, SolveStats]:
        """Plans for the level's robots from ``states`` (R, 3) and ``controls`` (R, 2).

        ``refs`` (R, N+1, 2) are the chords' reference points; ``goal_headings`` (R,) and
        ``heading_on`` (R,) the goal heading and whether it is within the horizon. Returns
        ``None`` plans when IPOPT fails or times out.
        """
        s = self.settings
        travel = np.array([m.v_max_mps for m in self.models]) * self.step_s * s.knots
        extra = np.array([m.radius_m for m in self.models]) + s.margin_m
        near, dropped = obstacles.within_reach(
            states[:, :2], travel, extra, s.max_obstacle_slots, s.max_edge_slots
        )
        self._fit(near.radii_m.shape[0], near.edges.shape[0])
        slots = near.padded(self.slots, self.edge_slots)
        heading = np.stack([goal_headings, heading_on.astype(float)])
        p = np.concatenate(
            [
                states.T.ravel(order="F"), controls.T.ravel(order="F"),
                *[r.T.ravel(order="F") for r in refs], heading.ravel(order="F"),
                *[o.T.ravel(order="F") for o in slots.paths], slots.radii_m,
            slots.edges.reshape(-1),
            ]
        )  # fmt: skip
        guess, duals = self._initial_guess(t0_s, states, refs)
        guess = np.clip(guess, self._lbw, self._ubw)
        bounds = {"lbx": self._lbw, "ubx": self._ubw, "lbg": self._lbg, "ubg": self._ubg}
        start = time.perf_counter()
        iterations = 0
        ok, status, sol = False, "", {}
        attempts = [(self._warm, duals)] if duals is not None else []
        for solver, lam in [*attempts, (self._cold, None)]:
            try:
                if lam is not None:
                    sol = solver(x0=guess, p=p, lam_x0=lam[0], lam_g0=lam[1], **bounds)
                else:
                    sol = solver(x0=guess, p=p, **bounds)
            except RuntimeError as err:  # an evaluation error inside IPOPT: a failed solve
                status = str(err).splitlines()[0]
                continue
            stats = solver.stats()
            iterations += int(stats.get("iter_count", 0))
            status = str(stats.get("return_status", ""))
            ok = bool(stats.get("success", False)) or status == "Solved_To_Acceptable_Level"
            if ok:
                g = np.asarray(sol["g"]).ravel()
                ok = bool(np.all(g >= self._lbg - 1e-5) and np.all(g <= self._ubg + 1e-5))
            if ok:
                break
        wall_ms = (time.perf_counter() - start) * 1e3
        result = SolveStats(ok, status, iterations, wall_ms, dropped)
        if not ok:
            self._previous = self._duals = None
            return None, result
        w = np.asarray(sol["x"]).ravel()
        self._previous, self._previous_t0 = w, t0_s
        self._duals = (np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
        plans = [Plan(t0_s, self.step_s, X, U) for X, U in self._unpack(w)]
        return plans, result
