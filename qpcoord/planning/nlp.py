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
  the margin ``m`` covers the motion between knots (a base that starts with less than ``m``
  keeps what it has, less 1 mm, instead: :meth:`LevelPlanner.margins`);
* clearance :math:`|p_{ik} - c_e(p_{ik})|^2 \ge (r_i + m)^2` to every edge slot ``e``, a
  static polygon's edge ``a_e b_e`` with :math:`c_e(p) = a_e + \mathrm{clamp}_{[0,1]}
  ((p - a_e)\cdot(b_e - a_e) / |b_e - a_e|^2)(b_e - a_e)` its closest point (a function of ``p``
  with a continuous gradient): the exact clearance, one non-smooth row per edge. In a world of
  more than ``max_exact_polygons`` polygons (a warehouse's racks: tens of edges within reach,
  each a row per knot and base, and solves five times slower) instead:
* clearance :math:`n_{ike} \cdot p_{ik} - c_{ike} \ge r_i + m` to every piece slot ``e``, a
  convex piece of the static polygons (a convex polygon whole, a non-convex one's edges,
  :func:`~qpcoord.planning.problem.convex_pieces`): the half-plane through the piece's point
  closest to the knot's reference point, facing it
  (:meth:`~qpcoord.planning.problem.Obstacles.planes`). The piece lies wholly behind it, so
  the row is a linear, conservative form of the clearance, one per piece rather than one
  non-smooth row per edge, and the plan keeps to the side of every piece the chord takes (the
  guidance chose it); planes from the previous plan would hold a plan to its own side of a
  rack for good, whatever the chord. A solve that falls short of a clearance (a reference that
  clips a corner gives planes no plan can keep) is solved again, up to ``PLANE_ROUNDS`` times,
  behind the planes of the plan it found. Knots are at most :math:`v_{max} h < 2 (r_i + m)`
  apart, so a plan whose knots all keep off the edges, or in front of their planes, cannot
  step through a polygon;
* cost :math:`\sum_k w_{ref} |p_{ik} - c_{ik}|^2 + w_{\Delta v} \Delta v_k^2 +
  w_{\Delta\omega} \Delta\omega_k^2 + w_{goal} |p_{iN} - c_{iN}|^2 +
  w_\theta (1 - \cos(\theta_{iN} - \theta_{goal}))`, where :math:`c_{ik}` is the robot's elastic
  chord traversed at a nominal speed (its reference path) and the heading term is on when the
  goal is within the horizon.

The NLP is written in stages, as an optimal control problem: stage ``k`` holds every base's
state :math:`(x, y, \theta)_k` with its previous control :math:`(v, \omega)_{k-1}` (so that the
acceleration bounds and their cost are functions of one stage) and, for :math:`k < N`, its
controls :math:`(v, \omega)_k`; every constraint row is a function of one stage, or the dynamics
linking stage ``k`` to ``k + 1``. Fatrop (through CasADi) exploits that structure: each interior-
point iteration factorises the KKT system by a Riccati recursion over the stages instead of a
general sparse factorisation, about three times faster than IPOPT with MUMPS on the same NLP
(``benchmarks/base_planner.py``). A replan starts Fatrop from the previous plan shifted by the
time elapsed, with a small barrier parameter (Fatrop takes no initial multipliers); a solve
that does not converge is retried by Fatrop from the references (a cold start). With
``nlp_solver: ipopt`` IPOPT alone solves the same NLP, a replan starting from the previous
primal-dual solution shifted (every constraint row's multiplier moves to the row of the same
constraint that many knots later).

Where that fails too, the level is planned on the *relaxed* NLP: every clearance row of base
``i`` at knot ``k`` gains a slack :math:`\sigma_{ik} \ge 0` (a pair's row
:math:`\sigma_{ik} + \sigma_{jk}`), priced :math:`w_\sigma (\sigma_{ik} + \sigma_{ik}^2)` in the
cost. It always has a solution. A higher-priority robot whose predicted path sweeps through a
base faster than the base can get out of its way leaves the hard NLP without one; the relaxed
NLP then gives the plan that falls short of the clearances least (the safety layer still keeps
contact impossible), where the base would otherwise keep a stale plan or stand. The linear term
makes the penalty exact: wherever the hard NLP has a solution and its multipliers are below
:math:`w_\sigma`, the relaxed NLP's optimum is that solution with zero slacks, so a solve that
only failed to converge gets the same plan. It is solved by the level's solver from the shifted
plan (else the references), then, with Fatrop, by IPOPT, whose restoration phase recovers from
starts Fatrop cannot. A plan whose slacks exceed :data:`RELAXED_SLACK` is reported as relaxed
(``relaxed_plans`` in the run table); the next replan starts on the hard NLP again.

Only obstacles within reach of the horizon take slots
(:meth:`~qpcoord.planning.problem.Obstacles.reachable`: what the robots' top speeds can bring
them to); a planner with too few slots for them is rebuilt with twice as many, up to
``max_obstacle_slots``, ``max_edge_slots`` and ``max_piece_slots``, beyond which the farthest
are left out and counted in ``planner_obstacles_dropped``.

Each solver is built once per shape (models of the level, ``N``, obstacle slots), with
``expand=True`` and parameters for everything that changes, and shared by every planner of that
shape in the thread. Both solvers are bounded by
iterations only (``max_iter`` cold, ``WARM_MAX_ITER`` warm), never by CPU or wall time, so the
plan does not depend on the machine's speed or load. A solve every solver fails never raises:
the caller keeps its last plan (or stops the robot) and counts the failure.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache, partial
from typing import Any, TypeVar

import casadi as ca
import numpy as np

from qpcoord.geometry import Array, Index, closest_on_segments, norms
from qpcoord.motion.plan import Plan
from qpcoord.planning.problem import Obstacles, PlannerSettings, bucket
from qpcoord.planning.threads import pin_casadi_blas
from qpcoord.planning.unicycle import rk4_step
from qpcoord.robots.model import Drive, RobotModel

#: Iterations a warm-started replan gets before it is retried from a cold start.
WARM_MAX_ITER = 30
#: Barrier parameter a warm start begins with (Fatrop's default, for a cold start, is 0.1): the
#: shifted plan is near the optimum, and a large barrier first pushes it away from its active
#: constraints. Fatrop does not take initial multipliers, so a much smaller one does not help.
WARM_MU = 1e-2
#: How much less than its present clearance a base starting inside a margin must keep (m).
MARGIN_GIVE_M = 1e-3
#: Price of a clearance's slack, per square metre (its rows are squared distances) and per
#: square metre squared: an exact penalty, so the relaxed NLP's optimum is the hard NLP's
#: whenever that one has a solution.
SLACK_WEIGHT = 1e3
#: A relaxed plan's slacks up to this (m^2) keep the clearances: the solver's own tolerance.
RELAXED_SLACK = 1e-5
#: An attempt of a solve: its solver's name, its guess and its initial multipliers.
_Attempt = tuple[str, Callable[[], list[tuple[Array, Array]]], tuple[Array, Array] | None]
#: Solves again behind the half-planes of a plan that fell short of a clearance (``solve``).
PLANE_ROUNDS = 2
#: A stage's state per base: position, heading and the previous control (v, omega).
STATE = 5
#: A stage's controls per base.
CONTROLS = 2


def fatrop_options(
    settings: PlannerSettings, equality: list[bool], *, warm: bool
) -> dict[str, Any]:
    """Fatrop's options: the stage structure detected from the NLP's sparsity, ``equality``
    marking the rows that are equalities; bounded by iterations only, never by CPU or wall
    time. A warm start begins with a small barrier parameter."""
    inner: dict[str, Any] = {
        "print_level": 0,
        "max_iter": settings.max_iter,
        "tol": 1e-6,
        "tol_acceptable": 1e-4,
    }
    if warm:
        inner |= {"mu_init": WARM_MU, "max_iter": WARM_MAX_ITER}
    return {
        "expand": True,
        "print_time": False,
        "structure_detection": "auto",
        "equality": equality,
        "fatrop": inner,
    }


def nlp_solver(name: str, plugin: str, problem: dict[str, Any], options: dict[str, Any]) -> Any:
    """CasADi's ``nlpsol`` with CasADi's BLAS then held to one thread
    (:mod:`qpcoord.planning.threads`: a plan must not depend on the machine's cores)."""
    solver = ca.nlpsol(name, plugin, problem, options)
    pin_casadi_blas()
    return solver


_T = TypeVar("_T")
#: Per thread, the NLPs and solvers built, by shape and part, most recently used last
#: (:func:`_shared`).
_BUILT = threading.local()
#: How many of them a thread keeps.
BUILT_KEPT = 64


def _shared(shape: tuple[Any, ...], part: str, build: Callable[[], _T]) -> _T:
    """``part`` (an NLP or one of its solvers) of a planner of ``shape`` -- its models, step,
    walls, settings and slots, everything the NLP is built from -- built by ``build`` the first
    time it is asked for and shared from then on, by every planner of that shape in the thread
    (the levels of one robot model, the runs of a batch worker or a test session). A solver's
    output depends only on its inputs, never on the solves it did before, so sharing it changes
    no plan (tested). Building a planner's NLP and its two solvers takes as long as some thirty
    of its solves. Per thread: a Dask worker with several threads runs several solves at once,
    and a solver's statistics are those of its last call. The least recently used beyond
    :data:`BUILT_KEPT` are let go."""
    built: OrderedDict[tuple[Any, ...], Any] | None = getattr(_BUILT, "parts", None)
    if built is None:
        built = _BUILT.parts = OrderedDict()
    key = (*shape, part)
    if key in built:
        built.move_to_end(key)
    else:
        built[key] = build()
        while len(built) > BUILT_KEPT:
            built.popitem(last=False)
    part_built: _T = built[key]
    return part_built


def ipopt_options(settings: PlannerSettings, *, warm: bool) -> dict[str, Any]:
    """IPOPT's options: bounded by iterations only, never by CPU or wall time, so a plan is the
    same on any machine and under any load. A warm start begins from the shifted primal-dual
    solution with a small barrier."""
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
    #: Solves tried: 1 when the first (warm, or cold without a previous plan) converged.
    attempts: int = 0
    #: The plan gives up some clearance (the relaxed NLP's slacks above RELAXED_SLACK).
    relaxed: bool = False


@dataclass
class _Nlp:
    """One NLP of a level: the CasADi problem, the bounds of its rows and variables, where each
    base's states, previous controls, controls and slacks sit in its stacked stages, and the
    keys of its rows and variables (group, knot, position) for shifting them."""

    problem: dict[str, Any]
    lbg: Array
    ubg: Array
    lbw: Array
    ubw: Array
    at_state: list[Index]
    at_previous: list[Index]
    at_control: list[Index]
    at_slack: list[Index]
    keys: dict[str, list[tuple[Any, int, int]]] = field(default_factory=dict)

    @classmethod
    def laid_out(
        cls, problem: dict[str, Any], lbg: Array, ubg: Array, robots: int, knots: int, *, soft: bool
    ) -> _Nlp:
        """The index maps of stages ``[S_k, U_k (k < N), L_k (k >= 1, soft)]``, free bounds."""
        R, N = robots, knots
        sizes = [
            STATE * R + (CONTROLS * R if k < N else 0) + (R if soft and k else 0)
            for k in range(N + 1)
        ]
        stage = np.concatenate([[0], np.cumsum(sizes)[:-1]])[:, None]
        n_w = int(sum(sizes))
        slack_at = stage[1:, 0] + STATE * R + np.where(np.arange(1, N + 1) < N, CONTROLS * R, 0)
        return cls(
            problem, lbg, ubg, np.full(n_w, -np.inf), np.full(n_w, np.inf),
            at_state=[stage + STATE * i + np.arange(3) for i in range(R)],
            at_previous=[stage + STATE * i + np.arange(3, STATE) for i in range(R)],
            at_control=[
                stage[:N] + STATE * R + CONTROLS * i + np.arange(CONTROLS) for i in range(R)
            ],
            at_slack=[slack_at + i for i in range(R)] if soft else [],
        )  # fmt: skip

    @property
    def soft(self) -> bool:
        return bool(self.at_slack)

    def unpack(self, w: Array) -> list[tuple[Array, Array]]:
        """Every base's states (N+1, 3) and controls (N, 2)."""
        return [(w[xs], w[us]) for xs, us in zip(self.at_state, self.at_control, strict=True)]

    def pack(self, plans: list[tuple[Array, Array]], controls: Array) -> Array:
        """The stacked stages of every base's states and controls, each stage's previous
        control that of the stage before (``controls`` before the first); slacks zero."""
        w = np.zeros(self.lbw.shape[0])
        for i, (X, U) in enumerate(plans):
            w[self.at_state[i]] = X
            w[self.at_control[i]] = U
            w[self.at_previous[i]] = np.vstack([controls[i], U])
        return w

    def slack(self, w: Array) -> float:
        """The largest slack of ``w`` (zero for the NLP with hard clearances)."""
        return float(max((w[at].max() for at in self.at_slack), default=0.0))


@dataclass
class _Symbols:
    """A level NLP's CasADi symbols. Stage ``k``: every base's (x, y, theta, v_prev,
    omega_prev) ``S[k]``, then (k < N) its (v, omega) ``U[k]``, then (k >= 1, soft) its slack
    ``L[k]``; the parameters: the start, the references, the goal heading with its weight
    switch, the disc slots, the pieces' half-planes per knot and every clearance's margin
    (:meth:`LevelPlanner.margins`)."""

    S: list[Any]
    U: list[Any]
    L: list[Any]
    x0: Any
    u0: Any
    ref: list[Any]
    heading: Any
    obs: list[Any]
    obs_r: Any
    edges: list[Any]
    planes: list[Any]
    disc_m: Any
    edge_m: Any
    piece_m: Any
    pair_m: Any

    @classmethod
    def of(cls, knots: int, slots: int, edge_slots: int, piece_slots: int, robots: int
           ) -> _Symbols:  # fmt: skip
        N, K, E, P, R = knots, slots, edge_slots, piece_slots, robots
        return cls(
            S=[ca.SX.sym(f"S{k}", STATE, R) for k in range(N + 1)],
            U=[ca.SX.sym(f"U{k}", CONTROLS, R) for k in range(N)],
            L=[ca.SX.sym(f"L{k}", 1, R) for k in range(N + 1)],  # L[0] unused
            x0=ca.SX.sym("x0", 3, R),
            u0=ca.SX.sym("u0", 2, R),
            ref=[ca.SX.sym(f"ref{i}", 2, N + 1) for i in range(R)],
            heading=ca.SX.sym("heading", 2, R),
            obs=[ca.SX.sym(f"obs{k}", 2, N + 1) for k in range(K)],
            obs_r=ca.SX.sym("obs_r", K),
            edges=[ca.SX.sym(f"edge{e}", 4) for e in range(E)],  # a_x, a_y, b_x, b_y
            # Knot k's half-planes (n_x, n_y, c) of every base and piece slot, k = 1..N.
            planes=[ca.SX.sym(f"plane{k}", 3, R * P) for k in range(1, N + 1)],
            disc_m=ca.SX.sym("disc_m", R, K),
            edge_m=ca.SX.sym("edge_m", R, E),
            piece_m=ca.SX.sym("piece_m", R, P),
            pair_m=ca.SX.sym("pair_m", R, R),
        )

    def variables(self, *, soft: bool) -> tuple[Any, list[tuple[Any, int, int]]]:
        """The stacked stages ``w`` (each stage's states, controls, slacks) and the key
        (group, knot, position) of each of its entries."""
        R, N = self.x0.shape[1], len(self.U)
        stages: list[Any] = []
        keys: list[tuple[Any, int, int]] = []
        for k in range(N + 1):
            stages.append(ca.vec(self.S[k]))
            keys += [(("S", i), k, pos) for i in range(R) for pos in range(STATE)]
            if k < N:
                stages.append(ca.vec(self.U[k]))
                keys += [(("U", i), k, pos) for i in range(R) for pos in range(CONTROLS)]
            if soft and k:
                stages.append(ca.vec(self.L[k]))
                keys += [(("L", i), k, 0) for i in range(R)]
        return ca.vertcat(*stages), keys

    def parameters(self) -> Any:
        """The parameter vector, in the order :meth:`LevelPlanner.solve` fills it."""
        return ca.vertcat(
            ca.vec(self.x0), ca.vec(self.u0), *[ca.vec(r_) for r_ in self.ref],
            ca.vec(self.heading), *[ca.vec(o) for o in self.obs], self.obs_r, *self.edges,
            *[ca.vec(q) for q in self.planes],
            ca.vec(self.disc_m), ca.vec(self.edge_m), ca.vec(self.piece_m), ca.vec(self.pair_m),
        )  # fmt: skip


@dataclass
class _Rows:
    """A level NLP's constraint rows with their bounds and keys, and its cost, as they are
    written."""

    g: list[Any] = field(default_factory=list)
    lbg: list[float] = field(default_factory=list)
    ubg: list[float] = field(default_factory=list)
    keys: list[tuple[Any, int, int]] = field(default_factory=list)
    cost: Any = 0

    def add(self, expr: Any, lo: float, hi: float, group: Any, knot: int) -> None:
        """Constraint rows, keyed by (group, knot, position) for shifting their duals."""
        self.g.append(expr)
        n = int(expr.numel())
        self.lbg.extend([lo] * n)
        self.ubg.extend([hi] * n)
        self.keys.extend((group, knot, pos) for pos in range(n))


@dataclass
class LevelPlanner:
    """The NLP of one priority level's nonholonomic bases, built once and re-solved."""

    models: tuple[RobotModel, ...]
    step_s: float
    bounds: Array
    settings: PlannerSettings = field(default_factory=PlannerSettings)
    #: Disc, edge and piece slots (grown by :meth:`solve` when more are within reach).
    slots: int = 0
    edge_slots: int = 0
    piece_slots: int = 0
    _previous: Array | None = field(default=None, init=False)
    _previous_t0: float = field(default=0.0, init=False)

    def __post_init__(self) -> None:
        self.slots = self.slots or self.settings.obstacle_slots
        self.edge_slots = self.edge_slots or self.settings.edge_slots
        self.piece_slots = self.piece_slots or self.settings.piece_slots
        self._radii = np.array([m.radius_m for m in self.models])
        self._travel = (
            np.array([m.v_max_mps for m in self.models]) * self.step_s * self.settings.knots
        )
        self._build()

    @property
    def robots(self) -> int:
        return len(self.models)

    def _build(self) -> None:
        """The NLP with hard clearances and its two Fatrop (or IPOPT) solvers; the relaxed NLP
        and the rescuer are built when first needed. All of them are shared with every planner
        of the same shape (:func:`_shared`)."""
        s = self.settings
        self._hard = self._of_shape("hard", lambda: self._nlp(soft=False))
        self._warm = self._of_shape("warm", lambda: nlp_solver(
            "level_warm", s.nlp_solver, self._hard.problem, self._options(self._hard, warm=True)
        ))  # fmt: skip
        self._cold = self._of_shape("cold", lambda: nlp_solver(
            "level", s.nlp_solver, self._hard.problem, self._options(self._hard, warm=False)
        ))  # fmt: skip
        self._soft: _Nlp | None = None
        self._relaxer: Any = None
        self._rescuer: Any = None
        self._shift_maps: dict[tuple[str, int], Index] = {}
        self._duals: tuple[Array, Array] | None = None

    def _of_shape(self, part: str, build: Callable[[], _T]) -> _T:
        """``part`` of this planner's shape, built by ``build`` unless it was built before."""
        shape = (self.models, self.step_s, tuple(float(b) for b in self.bounds),
                 self.settings, self.slots, self.edge_slots, self.piece_slots)  # fmt: skip
        return _shared(shape, part, build)

    def _options(self, nlp: _Nlp, *, warm: bool) -> dict[str, Any]:
        """The level's solver's options for ``nlp`` (Fatrop needs to know its equality rows)."""
        s = self.settings
        if s.nlp_solver == "fatrop":
            equality = [lo == hi for lo, hi in zip(nlp.lbg, nlp.ubg, strict=True)]
            return fatrop_options(s, equality, warm=warm)
        return ipopt_options(s, warm=warm)

    def _nlp(self, *, soft: bool) -> _Nlp:
        """The level's NLP; ``soft``: every clearance row of base ``i`` at knot ``k`` relaxed by
        a slack :math:`\\sigma_{ik} \\ge 0` (a pair's by :math:`\\sigma_{ik} + \\sigma_{jk}`),
        priced :math:`w_\\sigma (\\sigma + \\sigma^2)` (:data:`SLACK_WEIGHT`)."""
        N, R = self.settings.knots, self.robots
        v = _Symbols.of(N, self.slots, self.edge_slots, self.piece_slots, R)
        rows, rk4 = _Rows(), rk4_step(self.step_s)
        for k in range(N + 1):
            if k < N:  # the dynamics to the next stage first, as the stage detection expects
                self._dynamics(rows, v, k, rk4)
            if k == 0:
                rows.add(ca.vec(v.S[0]) - ca.vec(ca.vertcat(v.x0, v.u0)), 0.0, 0.0, "start", -1)
            else:
                self._clearances(rows, v, k, soft=soft)
            if k < N:
                self._drive_limits(rows, v, k)
        for i in range(R):
            rows.cost += self.settings.w_goal * ca.sumsqr(v.S[N][:2, i] - v.ref[i][:, N])
            rows.cost += (
                v.heading[1, i] * self.settings.w_heading
                * (1 - ca.cos(v.S[N][2, i] - v.heading[0, i]))
            )  # fmt: skip
        w, x_keys = v.variables(soft=soft)
        problem = {"x": w, "f": rows.cost, "g": ca.vertcat(*rows.g), "p": v.parameters()}
        nlp = _Nlp.laid_out(problem, np.array(rows.lbg), np.array(rows.ubg), R, N, soft=soft)
        nlp.keys = {"g": rows.keys, "x": x_keys}
        self._bound(nlp)
        return nlp

    def _dynamics(self, rows: _Rows, v: _Symbols, k: int, rk4: ca.Function) -> None:
        """Every base's stage ``k + 1``: its ``rk4`` step from stage ``k``, and the control."""
        for i in range(self.robots):
            step = ca.vertcat(rk4(v.S[k][:3, i], v.U[k][:, i]), v.U[k][:, i])
            rows.add(v.S[k + 1][:, i] - step, 0.0, 0.0, ("dyn", i), k)

    def _clearances(self, rows: _Rows, v: _Symbols, k: int, *, soft: bool) -> None:
        """Knot ``k``'s clearance rows to disc slots, piece slots and the level's other bases,
        with their reference cost (and the slacks' price, ``soft``)."""
        s = self.settings

        def with_slacks(gap: Any, *bases: int) -> Any:
            """A clearance row ``gap >= 0`` of ``bases`` at knot ``k``, with their slacks."""
            return gap + sum(v.L[k][i] for i in bases) if soft else gap

        for i, m in enumerate(self.models):
            r, p = m.radius_m, v.S[k][:2, i]
            for j in range(self.slots):
                d = p - v.obs[j][:, k]
                gap = ca.dot(d, d) - (r + v.obs_r[j] + v.disc_m[i, j]) ** 2
                rows.add(with_slacks(gap, i), 0.0, ca.inf, ("obs", i, j), k)
            for e in range(self.edge_slots):
                a, ab = v.edges[e][:2], v.edges[e][2:] - v.edges[e][:2]
                t = ca.fmin(ca.fmax(ca.dot(p - a, ab) / (ca.dot(ab, ab) + 1e-12), 0.0), 1.0)
                d = p - (a + t * ab)
                gap = ca.dot(d, d) - (r + v.edge_m[i, e]) ** 2
                rows.add(with_slacks(gap, i), 0.0, ca.inf, ("edge", i, e), k)
            for e in range(self.piece_slots):
                plane = v.planes[k - 1][:, i * self.piece_slots + e]
                gap = ca.dot(plane[:2], p) - plane[2] - (r + v.piece_m[i, e])
                rows.add(with_slacks(gap, i), 0.0, ca.inf, ("piece", i, e), k)
            rows.cost += s.w_ref * ca.sumsqr(p - v.ref[i][:, k])
            if soft:
                rows.cost += SLACK_WEIGHT * (v.L[k][i] + v.L[k][i] ** 2)
        for i in range(self.robots):
            for j in range(i + 1, self.robots):
                rr = self.models[i].radius_m + self.models[j].radius_m + v.pair_m[i, j]
                d = v.S[k][:2, i] - v.S[k][:2, j]
                gap = ca.dot(d, d) - rr**2
                rows.add(with_slacks(gap, i, j), 0.0, ca.inf, ("pair", i, j), k)

    def _drive_limits(self, rows: _Rows, v: _Symbols, k: int) -> None:
        """Knot ``k``'s acceleration bounds (and skid-steer wheel speeds), with their cost."""
        s, h = self.settings, self.step_s
        for i, m in enumerate(self.models):
            u, du = v.U[k][:, i], v.U[k][:, i] - v.S[k][3:, i]
            rows.add(du[0], -m.a_max_mps2 * h, m.a_max_mps2 * h, ("dv", i), k)
            rows.add(du[1], -m.alpha_max_radps2 * h, m.alpha_max_radps2 * h, ("dw", i), k)
            if m.drive is Drive.SKID_STEER and np.isfinite(m.wheel_speed_max_mps):
                half, v_w = m.track_m / 2.0, m.wheel_speed_max_mps
                rows.add(u[0] + half * u[1], -v_w, v_w, ("right", i), k)
                rows.add(u[0] - half * u[1], -v_w, v_w, ("left", i), k)
            rows.cost += s.w_dv * du[0] ** 2 + s.w_dw * du[1] ** 2

    def _bound(self, nlp: _Nlp) -> None:
        """The walls on every knot's position after the first, the drive's bounds on controls,
        slacks non-negative."""
        xmin, ymin, xmax, ymax = (float(b) for b in self.bounds)
        for i, m in enumerate(self.models):
            r = m.radius_m
            at_xy, at_u = nlp.at_state[i][1:, :2], nlp.at_control[i]
            nlp.lbw[at_xy], nlp.ubw[at_xy] = [xmin + r, ymin + r], [xmax - r, ymax - r]
            nlp.lbw[at_u] = [m.v_min_mps, -m.omega_max_radps]
            nlp.ubw[at_u] = [m.v_max_mps, m.omega_max_radps]
            if nlp.soft:
                nlp.lbw[nlp.at_slack[i]] = 0.0

    def _solver(self, attempt: str) -> Any:
        """The solver of an attempt: ``warm`` and ``cold`` on the NLP; ``relaxed``, the level's
        solver on the relaxed NLP, and (with Fatrop) ``rescue``, IPOPT on it -- built on first
        use: most levels never need them."""
        s = self.settings
        if attempt == "relaxed" and self._relaxer is None:
            soft = self._relaxed()
            self._relaxer = self._of_shape("relaxed", lambda: nlp_solver(
                "level_relaxed", s.nlp_solver, soft.problem, self._options(soft, warm=False)
            ))  # fmt: skip
        if attempt == "rescue" and self._rescuer is None:
            soft = self._relaxed()
            self._rescuer = self._of_shape("rescue", lambda: nlp_solver(
                "level_ipopt", "ipopt", soft.problem, ipopt_options(s, warm=False)
            ))  # fmt: skip
        solvers = {
            "warm": self._warm, "cold": self._cold, "relaxed": self._relaxer,
            "rescue": self._rescuer,
        }  # fmt: skip
        return solvers[attempt]

    def _relaxed(self) -> _Nlp:
        """The relaxed NLP, built on first use."""
        if self._soft is None:
            self._soft = self._of_shape("soft", lambda: self._nlp(soft=True))
        return self._soft

    def _fit(self, discs: int, edges: int, pieces: int) -> None:
        """Rebuild with more slots if ``discs``, ``edges`` or ``pieces`` do not fit (never
        fewer: the warm start of a planner is worth more than a smaller NLP)."""
        s = self.settings
        slots = max(self.slots, bucket(discs, s.obstacle_slots, s.max_obstacle_slots))
        edge_slots = max(self.edge_slots, bucket(edges, s.edge_slots, s.max_edge_slots))
        piece_slots = max(self.piece_slots, bucket(pieces, s.piece_slots, s.max_piece_slots))
        shape = (slots, edge_slots, piece_slots)
        if shape != (self.slots, self.edge_slots, self.piece_slots):
            self.slots, self.edge_slots, self.piece_slots = shape
            self._previous = self._duals = None
            self._build()

    def _shift_map(self, which: str, shift: int) -> Index:
        """Index of the row ``shift`` knots later in the same group (its last row if none)."""
        key = (which, shift)
        if key not in self._shift_maps:
            keys = self._hard.keys[which]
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

    def _shift(self, t0: float) -> int | None:
        """The knots elapsed since the previous plan, ``None`` without one within the horizon."""
        if self._previous is None:
            return None
        shift = round((t0 - self._previous_t0) / self.step_s)
        return shift if 0 <= shift < self.settings.knots else None

    def _shifted_duals(self, shift: int) -> tuple[Array, Array] | None:
        """The previous solve's multipliers moved by ``shift`` knots (IPOPT's warm start)."""
        if self._duals is None:
            return None
        return (
            self._duals[0][self._shift_map("x", shift)],
            self._duals[1][self._shift_map("g", shift)],
        )

    def _shifted_guess(self, shift: int, x0: Array) -> list[tuple[Array, Array]]:
        """The previous plans shifted by ``shift`` knots and started at ``x0``."""
        assert self._previous is not None
        shifted = []
        for (X, U), start in zip(self._hard.unpack(self._previous), x0, strict=True):
            Xs = np.vstack([X[shift:], np.repeat(X[-1:], shift, axis=0)])
            Us = np.vstack([U[shift:], np.zeros((shift, 2))])
            Xs[0] = start
            shifted.append((Xs, Us))
        return shifted

    def _reference_guess(self, x0: Array, refs: Array) -> list[tuple[Array, Array]]:
        """The references driven along at their own pace, headings along them."""
        guesses = []
        for start, ref in zip(x0, refs, strict=True):
            d = np.diff(ref, axis=0)
            theta = np.where(
                np.linalg.norm(d, axis=1) > 1e-6, np.arctan2(d[:, 1], d[:, 0]), start[2]
            )
            theta = np.unwrap(np.concatenate([[start[2]], theta]))
            X = np.column_stack([ref, theta])
            X[0] = start
            v = np.linalg.norm(d, axis=1) / self.step_s
            guesses.append((X, np.column_stack([v, np.diff(theta) / self.step_s])))
        return guesses

    def margins(self, states: Array, slots: Obstacles) -> tuple[Array, Array, Array, Array]:
        r"""The margin of every clearance of this solve: to disc slots (R, K), edge slots
        (R, E), piece slots (R, P: unused ones ``m``) and the level's other bases (R, R).

        It is the settings' margin ``m``, unless a base starts with less: then it is the present
        clearance ``c`` less :data:`MARGIN_GIVE_M`, :math:`\min(m, c - \epsilon)`, so the plan
        may not come closer than the base already is, and the NLP stays feasible. A base that
        has come within the margin of a robot standing at its goal (the safety layer lets it)
        could otherwise never be planned again: no plan can open the margin by the first knot.
        The next replan restores the margin once the base is clear of it.
        """
        m, give = self.settings.margin_m, MARGIN_GIVE_M
        radii = self._radii
        xy = states[:, :2]
        reach = radii[:, None] + slots.radii_m[None]
        disc = norms(xy[:, None] - slots.paths[None, :, 0]) - reach
        edges = slots.edges
        closest = closest_on_segments(xy, edges[:, 0], edges[:, 1])
        edge = norms(xy[:, None] - closest) - radii[:, None]
        piece = np.full((xy.shape[0], self.piece_slots), np.inf)
        if slots.pieces:
            piece[:, : len(slots.pieces)] = slots.piece_clearance(xy)[0] - radii[:, None]
        pair_reach = radii[:, None] + radii[None]
        pair = norms(xy[:, None] - xy[None]) - pair_reach
        return (
            np.maximum(np.minimum(m, disc - give), give - reach),
            np.maximum(np.minimum(m, edge - give), give - radii[:, None]),
            np.maximum(np.minimum(m, piece - give), give - radii[:, None]),
            np.maximum(np.minimum(m, pair - give), give - pair_reach),
        )

    def _parameters(
        self,
        states: Array,
        controls: Array,
        refs: Array,
        heading: Array,
        slots: Obstacles,
        guesses: Array,
    ) -> Array:
        """The NLP's parameter vector (:meth:`_Symbols.parameters`) of a solve; the pieces'
        half-planes from the knots of ``guesses`` (R, N+1, 2)."""
        planes = slots.planes(guesses, self.piece_slots)  # (R, N+1, E, 3)
        return np.concatenate(
            [
                states.T.ravel(order="F"), controls.T.ravel(order="F"),
                *[r.T.ravel(order="F") for r in refs], heading.ravel(order="F"),
                *[o.T.ravel(order="F") for o in slots.paths], slots.radii_m,
                slots.edges.reshape(-1),
                *[planes[:, k].reshape(-1) for k in range(1, planes.shape[1])],
                *[m.ravel(order="F") for m in self.margins(states, slots)],
            ]
        )  # fmt: skip

    def _attempt(
        self, attempt: str, nlp: _Nlp, x0: Array, p: Array, duals: tuple[Array, Array] | None
    ) -> tuple[bool, str, dict[str, Any], int]:
        """One solve of ``nlp`` by ``attempt``'s solver from ``x0`` (and initial multipliers
        ``duals``): whether it converged to a point within every row's bounds (to 1e-5), its
        status, solution and iterations. An evaluation error inside the solver is a failed
        solve, never an exception."""
        solver = self._solver(attempt)
        start_duals = {} if duals is None else {"lam_x0": duals[0], "lam_g0": duals[1]}
        bounds = {"lbx": nlp.lbw, "ubx": nlp.ubw, "lbg": nlp.lbg, "ubg": nlp.ubg}
        try:
            sol = solver(x0=x0, p=p, **bounds, **start_duals)
        except RuntimeError as err:
            return False, str(err).splitlines()[0], {}, 0
        stats = solver.stats()
        status = stats.get("return_status", "")
        if not isinstance(status, str):  # Fatrop's is a number; CasADi's unified one names it
            status = str(stats.get("unified_return_status", status))
        ok = bool(stats.get("success", False)) or status == "Solved_To_Acceptable_Level"
        if ok:
            g = np.asarray(sol["g"]).ravel()
            ok = bool(np.all(g >= nlp.lbg - 1e-5) and np.all(g <= nlp.ubg + 1e-5))
        return ok, status, sol, int(stats.get("iter_count", 0))

    def _first_of(
        self,
        attempts: list[
            tuple[str, Callable[[], list[tuple[Array, Array]]], tuple[Array, Array] | None]
        ],
        p: Array,
        controls: Array,
    ) -> tuple[bool, _Nlp, str, dict[str, Any], int, int]:
        """The attempts in turn until one converges: whether one did, its NLP, status and
        solution, and the iterations and attempts spent."""
        iterations, tried = 0, 0
        ok, nlp, status, sol = False, self._hard, "", dict[str, Any]()
        for attempt, guess, lam in attempts:
            tried += 1
            nlp = self._hard if attempt in ("warm", "cold") else self._relaxed()
            x0 = np.clip(nlp.pack(guess(), controls), nlp.lbw, nlp.ubw)
            ok, status, sol, its = self._attempt(attempt, nlp, x0, p, lam)
            iterations += its
            if ok:
                break
        return ok, nlp, status, sol, iterations, tried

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
        ``None`` plans when every solver fails.
        """
        s = self.settings
        near, dropped = obstacles.within_reach(
            states[:, :2],
            self._travel,
            self._radii + s.margin_m,
            s.max_obstacle_slots,
            s.max_edge_slots,
            s.max_piece_slots,
        )
        self._fit(near.radii_m.shape[0], near.edges.shape[0], len(near.pieces))
        slots = near.padded(self.slots, self.edge_slots)
        heading = np.stack([goal_headings, heading_on.astype(float)])
        shift = self._shift(t0_s)
        warm = None if shift is None else self._shifted_guess(shift, states)

        @cache
        def reference() -> list[tuple[Array, Array]]:
            return self._reference_guess(states, refs)

        # Every attempt keeps the knots behind the half-planes of the references: the chord's
        # side of every piece (a previous plan's would hold the plan to its own side for good).
        p = self._parameters(states, controls, refs, heading, slots, refs)

        # (attempt, its guess, its initial multipliers): warm from the shifted plan (IPOPT also
        # from the shifted multipliers), cold from the references, then the relaxed NLP from the
        # shifted plan if there is one, else from the references.
        Guess = Callable[[], list[tuple[Array, Array]]]
        attempts: list[_Attempt] = []
        if warm is not None and shift is not None:
            duals = self._shifted_duals(shift) if s.nlp_solver == "ipopt" else None
            attempts.append(("warm", lambda: warm, duals))
        attempts.append(("cold", reference, None))
        attempts.append(("relaxed", (lambda: warm) if warm is not None else reference, None))
        if s.nlp_solver != "ipopt":
            attempts.append(("rescue", reference, None))
        start = time.perf_counter()
        ok, nlp, status, sol, iterations, tried = self._first_of(attempts, p, controls)
        w = np.asarray(sol["x"]).ravel() if ok else np.zeros(0)
        relaxed = ok and nlp.slack(w) > RELAXED_SLACK
        for _ in range(PLANE_ROUNDS if slots.pieces else 0):
            if not relaxed:
                break
            # Short of a clearance: perhaps only of a guess's half-planes. Plan again behind
            # the planes of the plan found, from it.
            found = nlp.unpack(w)
            same: Guess = partial(list, found)
            again: list[_Attempt] = [("warm", same, None), ("relaxed", same, None)]
            p = self._parameters(states, controls, refs, heading, slots,
                                 np.stack([X[:, :2] for X, _ in found]))  # fmt: skip
            ok, nlp, status, sol, its, n = self._first_of(again, p, controls)
            iterations, tried = iterations + its, tried + n
            w = np.asarray(sol["x"]).ravel() if ok else np.zeros(0)
            relaxed = ok and nlp.slack(w) > RELAXED_SLACK
        wall_ms = (time.perf_counter() - start) * 1e3
        result = SolveStats(ok, status, iterations, wall_ms, dropped, tried, relaxed)
        if not ok:
            self._previous = self._duals = None
            return None, result
        bases = nlp.unpack(w)
        # The next replan starts from this plan, in the hard NLP's layout; IPOPT's multipliers
        # carry only from a solve of that NLP.
        self._previous, self._previous_t0 = self._hard.pack(bases, controls), t0_s
        self._duals = None
        if not nlp.soft:
            self._duals = (np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
        plans = [Plan(t0_s, self.step_s, X, U) for X, U in bases]
        return plans, result
