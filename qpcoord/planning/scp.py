r"""A large priority level of nonholonomic bases planned together by sequential convex programming.

The coupled NLP of :mod:`qpcoord.planning.nlp` grows out of reach beyond a few bases
(every pair of bases adds ``N`` non-convex rows), and planning the bases one at a time makes ``R``
NLPs, each against the others' stale plans. A level of more than ``max_coupled`` bases is
instead planned **together** by sequential convex programming (SCP; Augugliaro, Schoellig and
D'Andrea, "Generation of collision-free trajectories for a quadrocopter fleet: a sequential
convex programming approach", IROS 2012): a fixed number of convex QPs, each solved by OSQP,
each linearised about the previous one's solution.

**The iterate** is every base's controls :math:`\bar u_{ik}` and the states they roll out to
from the present state, :math:`\bar x_{i,k+1} = F(\bar x_{ik}, \bar u_{ik})` with ``F`` one RK4
step of the unicycle :math:`\dot x = v\cos\theta, \dot y = v\sin\theta, \dot\theta = \omega`
(CasADi gives ``F``, its Jacobians and the roll-out). It starts from the previous solution
shifted by the time elapsed, or from the reference path, made feasible for the drive (the
reference path too for a base whose shifted plan stands still while its reference moves: a
standing unicycle's linearisation cannot move it sideways, so it would stand for good). For the
same reason a base stuck a few centimetres beside its goal is seeded by its own NLP, the
level's other bases as discs on their guessed paths (``_seed_short``).

**One QP** in every base's states and controls:

* dynamics (:func:`~qpcoord.planning.unicycle.rk4_step`) linearised about the iterate,
  :math:`x_{k+1} = F(\bar x_k, \bar u_k) + A_k (x_k - \bar x_k) + B_k (u_k - \bar u_k)`, exact
  at the iterate;
* the drive's bounds as in the NLP: :math:`|v| \le v_{max}`, :math:`|\omega| \le
  \omega_{max}`, the change per knot from the present controls, the skid-steer wheel speeds;
* a trust region on the heading, :math:`|\theta_k - \bar\theta_k| \le \tau` (the dynamics are
  non-linear in the heading only);
* clearances as half-planes tangent to the keep-out discs at the iterate: for bases ``i, j`` at
  knot ``k`` with :math:`n = (\bar p_i - \bar p_j)/|\bar p_i - \bar p_j|`,
  :math:`n \cdot (p_i - p_j) \ge r_i + r_j + m`, which implies :math:`|p_i - p_j| \ge r_i +
  r_j + m` (Cauchy-Schwarz), so the half-plane is an inner approximation of the non-convex set;
  likewise to disc obstacles on their time-indexed paths, and to a static edge through its
  point closest to :math:`\bar p` (the edge lies behind that half-plane); and the walls. A
  row the iterate meets is hard (the iterate is then feasible for all hard rows); a row it
  violates has its own slack :math:`s \ge 0`, priced :math:`w_{slack}(s + s^2)` (exact L1 plus
  a quadratic), so every QP is feasible even when the iterate is not;
* the NLP's cost with the goal-heading term :math:`w_\theta (1 - \cos(\theta_N - \theta_g))`
  replaced by its second-order model at the goal, :math:`\tfrac{w_\theta}{2}(\theta_N -
  \theta_g)^2`.

**Keep right.** Two unicycles meeting head-on are a fixed point of plain SCP: the half-plane
normal to the line between them rewards braking, not swerving, and a standing unicycle's
first-order model cannot move sideways however it turns. Where two bodies close in within
``HEAD_ON_RAD`` of head-on (fading out up to twice that), the normal is turned by
``KEEP_RIGHT_RAD``, to each one's right as it heads for the other; a turned unit normal still
gives an inner approximation, so the rule costs no safety.

**Steps.** A step toward the QP's controls is taken only if it lowers the merit (the NLP's
cost plus every true clearance's violation priced as the slacks are, on the roll-out), halved
up to three times otherwise (then the trust region halves; it doubles back after a full step);
if no step improves, the QP is solved again in a trust region a quarter the size.
The new controls are rolled out again through ``F``, so a plan is always consistent with the
model. Only rows that can bind take part: pairs, obstacles, edges and walls
within reach of the horizon (the robots' top speeds), as for the NLP's slots; nothing within
reach is left out. Of those, a row the iterate meets by more than ``LAZY_MARGIN_M`` is deferred:
if the QP's solution violates one, the deferred rows it comes near are added and the QP solved
again from its solution and duals, so the last solution meets every row (a relaxation whose
solution is feasible solves the whole QP), while the factorisation carries only the rows near
binding. OSQP is bounded by iterations (``OSQP_ITERATIONS``, its rho adapted every
fixed number of them), never by time; a QP stopped there still gives a direction for the line
search. The QPs per replan are fixed (``COLD_ITERATIONS``, ``SCP_ITERATIONS``; fewer only when
a step changes nothing or none improves), so a plan is the same on any machine. A solve fails
only when the first QP does (OSQP finds it infeasible: its iterate meets every hard row, so it
should not). Every clearance row is tightened by ``CLEARANCE_BACKOFF_M`` against OSQP's
tolerance. Each QP starts OSQP from the iterate (the slacks at the iterate's violations) and
from the dual solution of the same rows (:func:`row_keys`) in the last QP, or in the previous
replan's last one, shifted by the knots elapsed.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any

import casadi as ca
import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from qpcoord.geometry import Array, closest_on_segments
from qpcoord.motion.plan import Plan
from qpcoord.planning.nlp import LevelPlanner, SolveStats
from qpcoord.planning.problem import Obstacles, PlannerSettings
from qpcoord.planning.unicycle import rk4_step
from qpcoord.robots.model import Drive, RobotModel

#: Convex QPs per replan from the previous solution: the next replan, a few sampling times
#: later, goes on from where this one stopped (as the real-time iteration of Diehl, Bock and
#: Schloeder, 2005, does with one), so the iterations spread over the replans.
SCP_ITERATIONS = 2
#: Convex QPs of a replan that starts from the references, not from a previous solution.
COLD_ITERATIONS = 12
#: Trust region on every knot's heading about the iterate (rad).
HEADING_TRUST_RAD = 0.3
#: The half-planes between moving bodies are turned by this (rad), so that each passes the
#: other on its right (see the module docstring).
KEEP_RIGHT_RAD = 0.3
#: ... where they close in within this angle of head-on (rad; fading out up to twice it).
HEAD_ON_RAD = np.pi / 8
#: A base whose shifted plan moves less than this per knot (m) while its reference moves more
#: over the horizon stands: its guess is laid along the reference again (see ``_guess``).
STANDING_M = 1e-3
#: Every clearance row of a QP is tightened by this (m). OSQP solves to a tolerance, and a
#: solution just inside a row's tolerance lies outside its half-plane, where the merit prices
#: the violation at ``w_slack``: steps toward it are refused and the replan stops early.
#: Without it the SCP's cost on the crossing of ``tests/planning/test_scp.py`` is more than
#: 10 % above the NLP's. Not a guarantee (a solution may still violate a row by more); the merit
#: on the true clearances judges every step.
CLEARANCE_BACKOFF_M = 0.005
#: A clearance row the iterate meets by more than this (m) is left out of the QP unless its
#: solution violates one; then the rows left out that the solution meets by less than a
#: quarter of this are added and the QP solved again (from its solution and duals), in the
#: ``LAZY_ROUNDS``-th round every row left out. The last solution meets every row, as if none
#: had been left out; most rows between the bases of a large level are far from binding, and
#: they are what makes OSQP's factorisation fill.
LAZY_MARGIN_M = 0.5
LAZY_ROUNDS = 3
#: Fractions of the step toward a QP's solution tried, longest first, until one improves the
#: merit (the cost with every clearance's violation priced as the slacks are).
STEP_FRACTIONS = (1.0, 0.5, 0.25, 0.125)
#: A replan stops once no step improves the merit within this fraction of the trust region.
MIN_TRUST = 1 / 16
#: The iterate counts as converged once no control moves by more than this.
CONVERGED = 1e-4
#: OSQP's iterations per QP: most QPs converge in 30-150; one that has not by then still gives
#: a direction, which the merit's line search judges like any other.
OSQP_ITERATIONS = 400
OSQP_SETTINGS: dict[str, Any] = {
    "eps_abs": 1e-3, "eps_rel": 1e-3, "max_iter": OSQP_ITERATIONS, "polishing": False,
    "adaptive_rho_interval": 50, "check_termination": 5, "verbose": False,
}  # fmt: skip
Index = NDArray[np.intp]
Keys = NDArray[np.int64]
_ACCEPTED = {
    osqp.SolverStatus.OSQP_SOLVED,
    osqp.SolverStatus.OSQP_SOLVED_INACCURATE,
    osqp.SolverStatus.OSQP_MAX_ITER_REACHED,
}


#: The kinds of rows a key tells apart (see :func:`row_keys`).
X0, DYNAMICS, DRIVE, FIRST_CHANGE, CHANGE, HEADING, PAIR, DISC, EDGE, WALL = range(10)
#: Set in the key of the bound ``s >= 0`` of a soft row's slack.
SLACK_KEY = np.int64(1) << 60
_KNOT_BITS, _INDEX_BITS, _COMP_BITS = 12, 16, 6


def row_keys(
    kind: int, a: ArrayLike = 0, b: ArrayLike = 0, knot: ArrayLike = 0, comp: ArrayLike = 0
) -> Keys:
    """The identity of QP rows (broadcast): their ``kind``, the bases or obstacles ``a, b`` they
    are about, the ``knot`` and the component. A row's dual solution is carried to the row of
    the same key in the next QP, and to the row ``shift`` knots earlier in the next replan
    (:func:`shifted_keys`); the knot is the key's lowest bits."""
    key = np.int64(kind) << np.int64(_COMP_BITS) | np.asarray(comp, np.int64)
    key = key << np.int64(_INDEX_BITS) | np.asarray(a, np.int64)
    key = key << np.int64(_INDEX_BITS) | np.asarray(b, np.int64)
    return np.asarray(key << np.int64(_KNOT_BITS) | np.asarray(knot, np.int64))


def shifted_keys(keys: Keys, shift: int) -> Keys:
    """``keys`` of a replan as the rows of the same constraints ``shift`` knots later are
    keyed; rows of the present state keep theirs, rows of knots already past get ``-1``."""
    kind = (keys & ~SLACK_KEY) >> np.int64(_KNOT_BITS + 2 * _INDEX_BITS + _COMP_BITS)
    knot = keys & np.int64((1 << _KNOT_BITS) - 1)
    moved = np.where(knot >= shift, keys - shift, -1)
    return np.asarray(np.where(kind == X0, keys, moved))


@lru_cache(maxsize=16)
def unicycle_functions(step_s: float, knots: int) -> tuple[ca.Function, ca.Function]:
    """``(rollout, linearised)``: the roll-out ``x0 (3,), U (2, N) -> X (3, N)`` of RK4 steps,
    and ``x (3,), u (2,) -> (F, dF/dx, dF/du)`` of one step."""
    rk4 = rk4_step(step_s)
    x = ca.SX.sym("x", 3)
    u = ca.SX.sym("u", 2)
    step = rk4(x, u)
    linearised = ca.Function(
        "linearised", [x, u], [step, ca.jacobian(step, x), ca.jacobian(step, u)]
    )
    return rk4.mapaccum(knots), linearised


@lru_cache(maxsize=16)
def drive_projection(knots: int, rows: int) -> ca.Function:
    """``U (2, N), u0 (2,), step (2,), G (rows, 2), g (rows,) -> U' (2, N)``: the controls
    ``U`` made to meet a drive's bounds ``G u <= g`` and ``|u_k - u_{k-1}| <= step`` knot by
    knot, each moved from the one before (``u0`` first, which meets them) toward its target as
    far as the change bounds and then the polygon allow."""
    U = ca.SX.sym("U", 2, knots)
    prev = ca.SX.sym("u0", 2)
    step = ca.SX.sym("step", 2)
    G = ca.SX.sym("G", rows, 2)
    g = ca.SX.sym("g", rows)
    inputs = [U, prev, step, G, g]
    out = []
    for k in range(knots):
        direction = ca.fmin(ca.fmax(U[:, k], prev - step), prev + step) - prev
        slack = ca.fmax(g - G @ prev, 0.0)
        rate = G @ direction
        fraction: Any = 1.0
        for r in range(rows):  # only the rows the step moves toward can stop it
            stop = ca.if_else(rate[r] > 1e-12, slack[r] / ca.fmax(rate[r], 1e-12), ca.inf)
            fraction = ca.fmin(fraction, stop)
        prev = prev + fraction * direction
        out.append(prev)
    return ca.Function("drive_projection", inputs, [ca.horzcat(*out)])


@dataclass(frozen=True)
class _Layout:
    """Where each base's states and controls sit in the QP's variable vector."""

    robots: int
    knots: int

    @property
    def per_robot(self) -> int:
        return 3 * (self.knots + 1) + 2 * self.knots

    def state(self, i: ArrayLike, k: ArrayLike, c: ArrayLike) -> Index:
        """Columns of state component ``c`` of base ``i`` at knot ``k`` (broadcast)."""
        return np.asarray(np.asarray(i) * self.per_robot + 3 * np.asarray(k) + np.asarray(c))

    def control(self, i: ArrayLike, k: ArrayLike, c: ArrayLike) -> Index:
        """Columns of control component ``c`` of base ``i`` at knot ``k`` (broadcast)."""
        base = np.asarray(i) * self.per_robot + 3 * (self.knots + 1)
        return np.asarray(base + 2 * np.asarray(k) + np.asarray(c))


class _Rows:
    """Linear rows ``lo <= A z <= up`` gathered as triplets. A clearance row the iterate
    violates is soft, with a slack each; one it meets by more than ``LAZY_MARGIN_M`` is
    deferred, left out until a QP's solution violates it (:meth:`admit`)."""

    def __init__(self, iterate: Array) -> None:
        self.iterate = iterate
        self.rows: list[NDArray[Any]] = []
        self.cols: list[NDArray[Any]] = []
        self.vals: list[NDArray[Any]] = []
        self.lo: list[NDArray[Any]] = []
        self.up: list[NDArray[Any]] = []
        self.keys: list[Keys] = []
        self.count = 0
        #: The slacks' values at the iterate: its violation of each soft row.
        self.violations: list[Array] = []
        #: Deferred rows: columns (m, c), values (m, c), lower bounds (m,), keys (m,).
        self.deferred: list[tuple[NDArray[Any], NDArray[Any], NDArray[Any], Keys]] = []

    @property
    def slacks(self) -> int:
        return sum(v.size for v in self.violations)

    def add(
        self, cols: ArrayLike, vals: ArrayLike, lo: ArrayLike, up: ArrayLike, keys: ArrayLike
    ) -> None:
        """Rows with ``cols`` and ``vals`` of shape (m, c), bounds and keys (m,)."""
        c, v = np.atleast_2d(cols), np.atleast_2d(vals)
        m = c.shape[0]
        self.rows.append(np.repeat(self.count + np.arange(m), c.shape[1]))
        self.cols.append(c.ravel())
        self.vals.append(v.ravel())
        self.lo.append(np.broadcast_to(np.asarray(lo, float), (m,)))
        self.up.append(np.broadcast_to(np.asarray(up, float), (m,)))
        self.keys.append(np.broadcast_to(np.asarray(keys, np.int64), (m,)))
        self.count += m

    def add_clearance(self, cols: ArrayLike, vals: ArrayLike, lo: ArrayLike, keys: Keys) -> None:
        """Rows ``vals . z[cols] >= lo``: hard where the iterate meets them (so it is feasible
        for every hard row), deferred where it meets them by more than ``LAZY_MARGIN_M``, else
        ``vals . z[cols] + s >= lo`` with a slack ``s >= 0`` each (the slacks are the variables
        after the iterate's)."""
        c, v = np.atleast_2d(cols), np.atleast_2d(vals)
        bound = np.broadcast_to(np.asarray(lo, float) + CLEARANCE_BACKOFF_M, (c.shape[0],))
        margin = np.einsum("mc,mc->m", v, self.iterate[c]) - bound
        far, soft = margin > LAZY_MARGIN_M, margin < 0.0
        met = ~far & ~soft
        self.add(c[met], v[met], bound[met], np.inf, keys[met])
        if far.any():
            self.deferred.append((c[far], v[far], bound[far], keys[far]))
        if soft.any():
            m = int(soft.sum())
            s = self.iterate.size + self.slacks + np.arange(m)
            self.add(np.column_stack([c[soft], s]), np.column_stack([v[soft], np.ones(m)]),
                     bound[soft], np.inf, keys[soft])  # fmt: skip
            self.add(s[:, None], np.ones((m, 1)), 0.0, np.inf, keys[soft] | SLACK_KEY)
            self.violations.append(-margin[soft])

    def admit(self, z: Array, *, every: bool = False) -> bool:
        """Add the deferred rows to the QP as hard rows (the iterate meets them) if ``z``
        violates one: those ``z`` meets by less than ``LAZY_MARGIN_M / 4`` (``every``: all of
        them), so that the next solution, near ``z``, is unlikely to violate another; whether
        there were any."""
        values = [np.einsum("mc,mc->m", v, z[c]) for c, v, _, _ in self.deferred]
        if not any(np.any(x < d[2]) for x, d in zip(values, self.deferred, strict=True)):
            return False
        kept, admitted = [], False
        for x, (c, v, bound, keys) in zip(values, self.deferred, strict=True):
            bad = np.full(bound.size, True) if every else x < bound + LAZY_MARGIN_M / 4
            if bad.any():
                self.add(c[bad], v[bad], bound[bad], np.inf, keys[bad])
                admitted = True
            if not bad.all():
                kept.append((c[~bad], v[~bad], bound[~bad], keys[~bad]))
        self.deferred = kept
        return admitted

    def build(self) -> tuple[sp.csc_matrix, Array, Array, Keys, Array]:
        """``(A, lo, up, keys, slacks)``, ``slacks`` the slacks' values at the iterate."""
        slacks = np.concatenate(self.violations) if self.violations else np.zeros(0)
        A = sp.coo_matrix(
            (np.concatenate(self.vals), (np.concatenate(self.rows), np.concatenate(self.cols))),
            shape=(self.count, self.iterate.size + slacks.size),
        ).tocsc()
        A.eliminate_zeros()  # the box's rows and the linearised dynamics hold exact zeros
        lo, up = np.concatenate(self.lo), np.concatenate(self.up)
        return A, lo, up, np.concatenate(self.keys), slacks


class _Session:
    """The QPs of one replan: OSQP updated in place while the pattern of rows stays the same (which
    rows are soft depends on the iterate, so it may not), else set up anew; each QP starts from
    the iterate and from the dual solution of the rows of the same keys in the last QP (or, for
    the first QP of a replan, the previous replan's last, shifted)."""

    def __init__(self, duals: tuple[Keys, Array] | None = None) -> None:
        self.solver: osqp.OSQP | None = None
        self.pattern: tuple[bytes, bytes, tuple[int, int]] | None = None
        #: The last QP's row keys and dual solution.
        self.duals = duals
        #: OSQP's iterations on the last QP.
        self.iterations = 0

    def solve(
        self,
        P: sp.csc_matrix,
        q: Array,
        A: sp.csc_matrix,
        lo: Array,
        up: Array,
        keys: Keys,
        guess: Array,
    ) -> tuple[Array | None, str]:
        """The QP's solution (or ``None``) and OSQP's status."""
        pattern = (A.indices.tobytes(), A.indptr.tobytes(), A.shape)
        if self.solver is not None and pattern == self.pattern:
            self.solver.update(q=q, l=lo, u=up, Ax=A.data)
        else:
            self.solver = osqp.OSQP(algebra="builtin")
            self.solver.setup(P=P, q=q, A=A, l=lo, u=up, **OSQP_SETTINGS)
            self.pattern = pattern
        self.solver.warm_start(x=guess, y=self._carried(keys))
        result = self.solver.solve(raise_error=False)
        self.iterations = int(result.info.iter)
        if result.info.status_val not in _ACCEPTED or result.x is None:
            self.solver = self.pattern = self.duals = None
            return None, str(result.info.status)
        self.duals = (keys, np.asarray(result.y))
        return np.asarray(result.x), str(result.info.status)

    def _carried(self, keys: Keys) -> Array:
        """The last dual solution on the rows ``keys``: a row's of the same key, else 0."""
        y = np.zeros(keys.size)
        if self.duals is not None:
            old_keys, old_y = self.duals
            order = np.argsort(old_keys, kind="stable")
            at = np.minimum(np.searchsorted(old_keys[order], keys), order.size - 1)
            found = old_keys[order[at]] == keys
            y[found] = old_y[order[at[found]]]
        return y


@dataclass(frozen=True)
class _Given:
    """What a replan is given besides the present states: the present controls (R, 2), the
    references (R, N+1, 2), goal headings and whether each is on (R,), and the obstacles
    (the arguments of :meth:`LevelSCP.solve`)."""

    controls: Array
    refs: Array
    goal_headings: Array
    heading_on: Array
    obstacles: Obstacles


@dataclass
class LevelSCP:
    """Every base of one large level planned together (see the module docstring)."""

    models: tuple[RobotModel, ...]
    step_s: float
    bounds: Array
    settings: PlannerSettings = field(default_factory=PlannerSettings)
    _previous: tuple[float, Array] | None = field(default=None, init=False)
    #: The last QP's row keys and dual solution, of the replan at ``_previous[0]``.
    _duals: tuple[Keys, Array] | None = field(default=None, init=False)
    #: The NLPs of single bases, by index (see ``_seed_short``).
    _own: dict[int, LevelPlanner] = field(default_factory=dict, init=False)

    @property
    def robots(self) -> int:
        return len(self.models)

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
        """Plans from ``states`` (R, 3) and ``controls`` (R, 2); the arguments are those of
        :meth:`qpcoord.planning.nlp.LevelPlanner.solve`. ``None`` when the first QP fails."""
        start = time.perf_counter()
        guess, cold = self._guess(t0_s, states, refs)
        U = self._feasible(guess, controls)
        X = self._rollout(states, U)
        given = _Given(controls, refs, goal_headings, heading_on, obstacles)
        seeded, dropped = self._seed_short(t0_s, states, X, U, given)
        if seeded:
            U = self._feasible(U, controls)
            X = self._rollout(states, U)
        merit = self._merit(X, U, given)
        trust = HEADING_TRUST_RAD
        session = _Session(self._carried_duals(t0_s))
        iterations, status, solved = 0, "", False
        for _ in range(COLD_ITERATIONS if cold else SCP_ITERATIONS):
            target, status = self._qp(states, X, U, trust, session, given)
            if target is None:
                break
            iterations += 1
            solved = True
            for fraction in STEP_FRACTIONS:  # the longest step toward the QP's that improves
                U_try = self._feasible(U + fraction * (target - U), controls)
                X_try = self._rollout(states, U_try)
                merit_try = self._merit(X_try, U_try, given)
                if merit_try < merit:
                    break
            else:  # no step improves: a smaller trust region, until it is too small to matter
                trust *= 0.25
                if trust < MIN_TRUST * HEADING_TRUST_RAD:
                    break
                continue
            moved = float(np.abs(U_try - U).max())
            U, X, merit = U_try, X_try, merit_try
            # The trust region shrinks after a shortened step and grows back after a full one.
            trust = min(2 * trust, HEADING_TRUST_RAD) if fraction == 1.0 else 0.5 * trust
            if moved < CONVERGED:
                break
        wall_ms = (time.perf_counter() - start) * 1e3
        stats = SolveStats(solved, status, iterations, wall_ms, dropped)
        if not solved:
            self._previous = self._duals = None
            return None, stats
        self._previous, self._duals = (t0_s, U), session.duals
        return [Plan(t0_s, self.step_s, X[i], U[i]) for i in range(self.robots)], stats

    def _seed_short(
        self,
        t0_s: float,
        states: Array,
        X: Array,
        U: Array,
        given: _Given,
    ) -> tuple[bool, int]:
        """Seed, in place in ``U``, every base stuck beside its goal with that base's own NLP
        (:class:`~qpcoord.planning.nlp.LevelPlanner`), the level's other bases as discs
        on their guessed paths; whether any was, and the obstacles the NLPs left out.

        Stuck: the goal is within the horizon (``heading_on``) and within the base's radius,
        and the guess ``(X, U)`` ends outside the goal tolerance and neither nearer the goal
        nor farther from it than the base is now by more than the tolerance. A slow unicycle's
        linearisation cannot move it sideways (the position's derivative in the heading is
        ``v h``): one a few centimetres beside its goal, heading along it, is a fixed point of
        the QPs, and it never arrives. The NLP's exact Hessian sees the manoeuvre (back up
        turning, come forward), and the QPs go on from there. A base that the guess moves away
        from its goal (making way for others) is not stuck and is left to the QPs."""
        refs, heading_on, obstacles = given.refs, given.heading_on, given.obstacles
        tolerance = self.settings.goal_tolerance_m
        radius = self._radius
        now = np.linalg.norm(states[:, :2] - refs[:, -1], axis=1)
        then = np.linalg.norm(X[:, -1, :2] - refs[:, -1], axis=1)
        short = (
            heading_on.astype(bool)
            & (now <= radius)
            & (then > tolerance)
            & (abs(then - now) <= tolerance)
        )
        seeded, dropped = False, 0
        for i in np.flatnonzero(short):
            others = np.arange(self.robots) != i
            around = Obstacles(
                np.concatenate([obstacles.paths, X[others, :, :2]]),
                np.concatenate([obstacles.radii_m, radius[others]]),
                obstacles.edges,
                obstacles.pieces,
            )
            one = slice(i, i + 1)
            plans, stats = self._own_nlp(int(i)).solve(
                t0_s, states[one], given.controls[one], refs[one], given.goal_headings[one],
                heading_on[one], around,
            )  # fmt: skip
            dropped += stats.dropped
            if plans is not None:
                U[i] = plans[0].inputs
                seeded = True
        return seeded, dropped

    def _own_nlp(self, i: int) -> LevelPlanner:
        """Base ``i``'s own NLP (built on first use, kept for its warm starts)."""
        if i not in self._own:
            self._own[i] = LevelPlanner((self.models[i],), self.step_s, self.bounds, self.settings)
        return self._own[i]

    def _carried_duals(self, t0_s: float) -> tuple[Keys, Array] | None:
        """The previous replan's last duals, keyed as the same rows are now (shifted by the
        knots elapsed); ``None`` after a cold start or a failure."""
        if self._previous is None or self._duals is None:
            return None
        shift = round((t0_s - self._previous[0]) / self.step_s)
        if not 0 <= shift < self.settings.knots:
            return None
        keys, y = self._duals
        return shifted_keys(keys, shift), y

    def _guess(self, t0_s: float, states: Array, refs: Array) -> tuple[Array, bool]:
        """Controls (R, N, 2): the previous ones shifted by the time elapsed (the last held),
        else those that run each base along its reference path; and those too for a base whose
        shifted plan stands still while its reference moves. About a standing unicycle the
        linearised dynamics cannot move it sideways, nor does a turn move it at all (the
        position's derivative in the heading is ``v``), so the QPs would keep it standing --
        two bases stopped nose to nose would stay so. Whether the guess is cold (some base's
        laid along its reference): a cold replan runs ``COLD_ITERATIONS``."""
        N, h = self.settings.knots, self.step_s
        if self._previous is not None:
            t_prev, U_prev = self._previous
            shift = round((t0_s - t_prev) / h)
            if 0 <= shift < N:
                U = np.concatenate([U_prev[:, shift:], np.repeat(U_prev[:, -1:], shift, 1)], 1)
                standing = np.abs(U[..., 0]).max(axis=1) * h < STANDING_M
                meant = np.linalg.norm(refs[:, -1] - refs[:, 0], axis=-1) > N * STANDING_M
                reseed = standing & meant
                if reseed.any():
                    U[reseed] = self._along(states[reseed], refs[reseed])
                return U, bool(reseed.any())
        return self._along(states, refs), True

    def _along(self, states: Array, refs: Array) -> Array:
        """Controls (R, N, 2) that run each base along its reference path."""
        N, h = self.settings.knots, self.step_s
        d = np.diff(refs, axis=1)  # (R, N, 2)
        length = np.linalg.norm(d, axis=-1)
        heading = np.where(length > 1e-6, np.arctan2(d[..., 1], d[..., 0]), np.nan)
        heading[:, 0] = np.where(np.isnan(heading[:, 0]), states[:, 2], heading[:, 0])
        for k in range(1, N):  # where the reference stands still, keep the heading
            heading[:, k] = np.where(np.isnan(heading[:, k]), heading[:, k - 1], heading[:, k])
        heading = np.unwrap(np.concatenate([states[:, 2:3], heading], axis=1), axis=1)
        return np.stack([length / h, np.diff(heading, axis=1) / h], axis=-1)

    def _feasible(self, U: Array, present: Array) -> Array:
        """``U`` (R, N, 2) made to meet the drive's bounds knot by knot (see
        :func:`drive_projection`), every base in one call."""
        R, N = U.shape[:2]
        G, g = self._drive_polygon  # (R, 8, 2), (R, 8)
        projected = self._functions[2](
            U.transpose(2, 0, 1).reshape(2, R * N), present.T, self._change_per_knot.T,
            G.transpose(1, 0, 2).reshape(G.shape[1], 2 * R), g.T,
        )  # fmt: skip
        return np.asarray(projected).reshape(2, R, N).transpose(1, 2, 0)

    @cached_property
    def _radius(self) -> Array:
        """Every base's radius (R,)."""
        return np.array([m.radius_m for m in self.models])

    @cached_property
    def _change_per_knot(self) -> Array:
        """The bounds (R, 2) on each base's change of ``(v, omega)`` per knot."""
        return np.array([[m.a_max_mps2, m.alpha_max_radps2] for m in self.models]) * self.step_s

    @cached_property
    def _drive_polygon(self) -> tuple[Array, Array]:
        """``G u <= g`` of every base: speed bounds, and the wheel speeds of skid steer."""
        G, g = [], []
        for m in self.models:
            rows: list[list[float]] = [[1, 0], [-1, 0], [0, 1], [0, -1]]
            bound = [m.v_max_mps, -m.v_min_mps, m.omega_max_radps, m.omega_max_radps]
            half = m.track_m / 2.0
            if m.drive is Drive.SKID_STEER and np.isfinite(m.wheel_speed_max_mps):
                rows += [[1, half], [-1, -half], [1, -half], [-1, half]]
                bound += [m.wheel_speed_max_mps] * 4
            else:  # the box again: every base has the same number of rows
                rows += rows
                bound += bound
            G.append(rows)
            g.append(bound)
        return np.array(G, float), np.array(g, float)

    @cached_property
    def _functions(self) -> tuple[ca.Function, ca.Function, ca.Function]:
        """``(rollout, linearised, projection)`` of :func:`unicycle_functions` and
        :func:`drive_projection` mapped over every base (and, for the linearisation, every
        knot): one call each per iterate."""
        N = self.settings.knots
        rollout, linearised = unicycle_functions(self.step_s, N)
        rows = self._drive_polygon[1].shape[1]
        return (
            rollout.map(self.robots),
            linearised.map(self.robots * N),
            drive_projection(N, rows).map(self.robots),
        )

    def _rollout(self, states: Array, U: Array) -> Array:
        """States (R, N+1, 3) that ``U`` (R, N, 2) drives the bases to from ``states``."""
        R, N = U.shape[:2]
        X = np.empty((R, N + 1, 3))
        X[:, 0] = states
        rolled = np.asarray(self._functions[0](states.T, U.transpose(2, 0, 1).reshape(2, -1)))
        X[:, 1:] = rolled.reshape(3, R, N).transpose(1, 2, 0)
        return X

    def _qp(
        self,
        states: Array,
        X: Array,
        U: Array,
        trust_rad: float,
        session: _Session,
        given: _Given,
    ) -> tuple[Array | None, str]:
        """One convex QP about the iterate ``(X, U)``; its controls (R, N, 2), or ``None``."""
        controls, obstacles = given.controls, given.obstacles
        s = self.settings
        R, N = self.robots, s.knots
        lay = _Layout(R, N)
        guess = np.concatenate([np.concatenate([X[i].ravel(), U[i].ravel()]) for i in range(R)])
        rows = _Rows(guess)
        i_all, k_all = np.arange(R), np.arange(N)
        c3 = np.arange(3)
        # Present states.
        rows.add(lay.state(i_all[:, None], 0, c3).reshape(-1, 1), np.ones((3 * R, 1)),
                 states.ravel(), states.ravel(),
                 row_keys(X0, a=i_all[:, None], comp=c3).ravel())  # fmt: skip
        # Dynamics linearised about the iterate: x_{k+1} - A x_k - B u_k = F - A xb - B ub.
        xb, ub = X[:, :-1].reshape(-1, 3), U.reshape(-1, 2)
        F, A, B = (np.asarray(v) for v in self._functions[1](xb.T, ub.T))
        A = A.reshape(3, -1, 3).transpose(1, 0, 2)  # (R N, 3, 3)
        B = B.reshape(3, -1, 2).transpose(1, 0, 2)  # (R N, 3, 2)
        rhs = F.T - np.einsum("mab,mb->ma", A, xb) - np.einsum("mab,mb->ma", B, ub)
        ii, kk = np.repeat(i_all, N), np.tile(k_all, R)
        cols = np.concatenate(
            [
                lay.state(ii[:, None, None], kk[:, None, None] + 1, c3[None, :, None]),
                np.broadcast_to(lay.state(ii[:, None, None], kk[:, None, None], c3), (R * N, 3, 3)),
                np.broadcast_to(
                    lay.control(ii[:, None, None], kk[:, None, None], np.arange(2)), (R * N, 3, 2)
                ),
            ],
            axis=2,
        )
        vals = np.concatenate([np.ones((R * N, 3, 1)), -A, -B], axis=2)
        rows.add(cols.reshape(-1, 6), vals.reshape(-1, 6), rhs.ravel(), rhs.ravel(),
                 row_keys(DYNAMICS, a=ii[:, None], knot=kk[:, None], comp=c3).ravel())  # fmt: skip
        # The drive: bounds, change per knot from the present controls, skid-steer wheels.
        G, g = self._drive_polygon
        cu = lay.control(i_all[:, None, None], k_all[None, :, None], np.arange(2))  # (R, N, 2)
        skid = np.array([m.drive is Drive.SKID_STEER and np.isfinite(m.wheel_speed_max_mps)
                         for m in self.models])  # fmt: skip
        for c in range(0, G.shape[1], 2):  # G's rows come in pairs, the second minus the first
            mine = i_all if c < 4 else i_all[skid]  # the others' last rows repeat the box
            rows.add(cu[mine].reshape(-1, 2), np.repeat(G[mine, c], N, axis=0),
                     -np.repeat(g[mine, c + 1], N), np.repeat(g[mine, c], N),
                     row_keys(DRIVE, a=mine[:, None], knot=k_all, comp=c).ravel())  # fmt: skip
        step = self._change_per_knot
        for c in range(2):
            first = cu[:, 0, c]
            rows.add(first[:, None], np.ones((R, 1)), controls[:, c] - step[:, c],
                     controls[:, c] + step[:, c],
                     row_keys(FIRST_CHANGE, a=i_all, comp=c))  # fmt: skip
            later = np.stack([cu[:, 1:, c], cu[:, :-1, c]], axis=-1).reshape(-1, 2)
            rows.add(later, np.tile([1.0, -1.0], (later.shape[0], 1)),
                     -np.repeat(step[:, c], N - 1), np.repeat(step[:, c], N - 1),
                     row_keys(CHANGE, i_all[:, None], knot=k_all[1:], comp=c).ravel())  # fmt: skip
        # Trust region on the headings.
        theta = lay.state(i_all[:, None], np.arange(1, N + 1)[None], 2).reshape(-1, 1)
        rows.add(theta, np.ones_like(theta, dtype=float),
                 X[:, 1:, 2].ravel() - trust_rad, X[:, 1:, 2].ravel() + trust_rad,
                 row_keys(HEADING, a=i_all[:, None], knot=k_all + 1).ravel())  # fmt: skip
        self._clearance_rows(rows, lay, states, X, obstacles)
        A_qp, lo, up, keys, slacks = rows.build()
        P, q = self._cost(lay, given, slacks.size)
        start = np.concatenate([guess, slacks])
        for rounds in itertools.count(1):  # until no deferred row is violated
            z, status = session.solve(P, q, A_qp, lo, up, keys, start)
            if z is None or not rows.admit(z, every=rounds == LAZY_ROUNDS):
                break
            A_qp, lo, up, keys, _ = rows.build()
            start = z
        if z is None:
            return None, status
        return z[cu], status

    def _clearance_rows(
        self, rows: _Rows, lay: _Layout, states: Array, X: Array, obstacles: Obstacles
    ) -> None:
        """Half-plane rows for every pair, obstacle, edge and wall within reach, at the knots
        they can bind at: a base moves at most ``v_max h`` per knot (an RK4 step of the unicycle
        moves it by at most ``|v| h``), so a row whose distance at the present states exceeds
        what both can close by knot ``k`` cannot bind there and is left out."""
        s, h = self.settings, self.step_s
        R, N = self.robots, s.knots
        radius = self._radius
        speed = np.array([m.v_max_mps for m in self.models])
        k = np.arange(1, N + 1)
        p = X[:, 1:, :2]  # (R, N, 2)
        vel = np.diff(X[:, :, :2], axis=1)  # motion into each knot (R, N, 2)
        px = lay.state(np.arange(R)[:, None], k[None], 0)  # (R, N) column of x; y is +1
        # Pairs of bases.
        gap = np.linalg.norm(states[:, None, :2] - states[None, :, :2], axis=-1)
        need = radius[:, None] + radius[None] + s.margin_m
        ii, jj = np.nonzero(np.triu(gap - need <= (speed[:, None] + speed[None]) * h * N, 1))
        if ii.size:
            n_vec = _keep_right(_unit(p[ii] - p[jj]), vel[ii] - vel[jj])  # (pairs, N, 2)
            cols = np.stack([px[ii], px[ii] + 1, px[jj], px[jj] + 1], axis=-1)
            vals = np.concatenate([n_vec, -n_vec], axis=-1)
            lo = np.broadcast_to(need[ii, jj][:, None], (ii.size, N))
            near = (gap - need)[ii, jj][:, None] <= (speed[ii] + speed[jj])[:, None] * h * k
            keys = row_keys(PAIR, a=ii[:, None], b=jj[:, None], knot=k)
            rows.add_clearance(cols[near], vals[near], lo[near], keys[near])
        # Discs on time-indexed paths.
        extra = radius + s.margin_m
        discs, edges = obstacles.reach_by_robot(states[:, :2], speed * h * N, extra)
        for o, i in zip(*np.nonzero(discs), strict=True):
            centre = obstacles.paths[o, 1:]  # (N, 2)
            n_vec = _keep_right(_unit(p[i] - centre), vel[i] - np.diff(obstacles.paths[o], axis=0))
            lo = radius[i] + obstacles.radii_m[o] + s.margin_m + np.einsum("kd,kd->k", n_vec,
                                                                           centre)  # fmt: skip
            apart = np.linalg.norm(centre - states[i, :2], axis=1) - obstacles.radii_m[o]
            near = apart - extra[i] <= speed[i] * h * k
            cols = np.stack([px[i], px[i] + 1], axis=-1)
            rows.add_clearance(cols[near], n_vec[near], lo[near], row_keys(DISC, i, o, k)[near])
        # Static edges, through the point of each closest to the iterate.
        for e, i in zip(*np.nonzero(edges), strict=True):
            a, b = obstacles.edges[e]
            closest = closest_on_segments(p[i], a[None], b[None])[:, 0]
            n_vec = _unit(p[i] - closest, fallback=_left_normal(a, b))
            lo = extra[i] + np.einsum("kd,kd->k", n_vec, closest)
            start = closest_on_segments(states[i : i + 1, :2], a[None], b[None])[0, 0]
            near = np.linalg.norm(states[i, :2] - start) - extra[i] <= speed[i] * h * k
            cols = np.stack([px[i], px[i] + 1], axis=-1)
            rows.add_clearance(cols[near], n_vec[near], lo[near], row_keys(EDGE, i, e, k)[near])
        # Walls.
        low, high = self.bounds[:2], self.bounds[2:]
        for i in range(R):
            reach = speed[i] * h * k
            for c in range(2):
                for side, (sign, wall) in enumerate(
                    ((1.0, low[c] + radius[i]), (-1.0, high[c] - radius[i]))
                ):
                    near = sign * (states[i, c] - wall) <= reach
                    if near.any():
                        lo = np.full(int(near.sum()), sign * wall)
                        keys = row_keys(WALL, i, 2 * c + side, k)[near]
                        rows.add_clearance(px[i][near][:, None] + c, np.full((lo.size, 1), sign),
                                           lo, keys)  # fmt: skip

    def _merit(self, X: Array, U: Array, given: _Given) -> float:
        """The NLP's cost of ``(X, U)`` plus every clearance's violation ``v`` (pairs, discs,
        edges, walls, at every knot) priced :math:`w_{slack}(v + v^2)`."""
        controls, refs, obstacles = given.controls, given.refs, given.obstacles
        goal_headings, heading_on = given.goal_headings, given.heading_on
        s = self.settings
        radius = self._radius
        p = X[:, 1:, :2]
        cost = s.w_ref * float(np.sum((p - refs[:, 1:]) ** 2))
        cost += s.w_goal * float(np.sum((p[:, -1] - refs[:, -1]) ** 2))
        dU = np.diff(np.concatenate([controls[:, None], U], axis=1), axis=1)
        cost += s.w_dv * float(np.sum(dU[..., 0] ** 2)) + s.w_dw * float(np.sum(dU[..., 1] ** 2))
        cost += s.w_heading * float(np.sum(heading_on * (1 - np.cos(X[:, -1, 2] - goal_headings))))
        need = radius[:, None] + radius[None] + s.margin_m
        gap = np.linalg.norm(p[:, None] - p[None], axis=-1)  # (R, R, N)
        pair = np.triu(np.ones((self.robots, self.robots), bool), 1)
        violations = [(need[:, :, None] - gap)[pair]]
        if obstacles.radii_m.size:
            d = np.linalg.norm(p[None] - obstacles.paths[:, None, 1:], axis=-1)  # (K, R, N)
            need_o = obstacles.radii_m[:, None, None] + radius[None, :, None] + s.margin_m
            violations.append(need_o - d)
        for a, b in obstacles.edges:
            closest = closest_on_segments(p.reshape(-1, 2), a[None], b[None])[:, 0]
            d = np.linalg.norm(p.reshape(-1, 2) - closest, axis=-1).reshape(p.shape[:2])
            violations.append(radius[:, None] + s.margin_m - d)
        low, high = self.bounds[:2], self.bounds[2:]
        violations += [low + radius[:, None, None] - p, p - (high - radius[:, None, None])]
        v = np.concatenate([np.maximum(x, 0.0).ravel() for x in violations])
        return cost + s.w_slack * float(np.sum(v + v**2))

    def _cost(self, lay: _Layout, given: _Given, slacks: int) -> tuple[sp.csc_matrix, Array]:
        """``(P, q)`` of ``z' P z / 2 + q' z``: the NLP's cost (see the module docstring)."""
        controls, refs = given.controls, given.refs
        goal_headings, heading_on = given.goal_headings, given.heading_on
        s = self.settings
        R, N = self.robots, s.knots
        n = R * lay.per_robot
        diag = np.zeros(n + slacks)
        q = np.zeros(n + slacks)
        off_rows: list[Index] = []
        off_cols: list[Index] = []
        off_vals: list[Array] = []
        for i in range(R):
            w = np.full(N, s.w_ref)
            w[-1] += s.w_goal
            for c in range(2):
                col = lay.state(i, np.arange(1, N + 1), c)
                diag[col] += 2 * w
                q[col] -= 2 * w * refs[i, 1:, c]
            if heading_on[i]:
                theta_n = int(lay.state(i, N, 2))
                diag[theta_n] += s.w_heading
                q[theta_n] -= s.w_heading * goal_headings[i]
            for c, weight in enumerate((s.w_dv, s.w_dw)):
                col = lay.control(i, np.arange(N), c)
                # weight * sum_k (u_k - u_{k-1})^2 with u_{-1} the present control
                d = np.full(N, 4 * weight)
                d[-1] = 2 * weight
                diag[col] += d
                q[col[0]] -= 2 * weight * controls[i, c]
                off_rows.append(col[:-1])
                off_cols.append(col[1:])
                off_vals.append(np.full(N - 1, -2 * weight))
        diag[n:] = 2 * s.w_slack
        q[n:] = s.w_slack
        size = n + slacks
        P = sp.coo_matrix(
            (
                np.concatenate([diag, *off_vals]),
                (np.concatenate([np.arange(size), *off_rows]),
                 np.concatenate([np.arange(size), *off_cols])),
            ),
            shape=(size, size),
        ).tocsc()  # fmt: skip
        return P, q


def _unit(d: Array, fallback: Array | None = None) -> Array:
    """``d`` (..., 2) normalised; where it vanishes, ``fallback`` (or the x axis)."""
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    default = np.array([1.0, 0.0]) if fallback is None else fallback
    return np.where(norm > 1e-9, d / np.where(norm > 1e-9, norm, 1.0), default)


def _keep_right(n: Array, closing: Array) -> Array:
    """Normals ``n`` (..., 2) from the other body to this one, turned counter-clockwise (to
    this one's right as it heads for the other) by ``KEEP_RIGHT_RAD`` where the two close in
    head-on: ``closing`` (..., 2), this one's motion relative to the other's, within
    ``HEAD_ON_RAD`` of ``-n``; by less up to twice that, not at all beyond."""
    speed = np.linalg.norm(closing, axis=-1)
    cos = -np.einsum("...d,...d->...", n, closing) / np.where(speed > 1e-9, speed, 1.0)
    angle = np.arccos(np.clip(cos, -1.0, 1.0))
    weight = np.clip(2.0 - angle / HEAD_ON_RAD, 0.0, 1.0) * (speed > 1e-9)
    turn = KEEP_RIGHT_RAD * weight
    c, s = np.cos(turn), np.sin(turn)
    return np.stack([c * n[..., 0] - s * n[..., 1], s * n[..., 0] + c * n[..., 1]], axis=-1)


def _left_normal(a: Array, b: Array) -> Array:
    """The unit normal to the left of the edge ``a b``."""
    d = b - a
    return np.asarray(np.array([-d[1], d[0]]) / max(float(np.linalg.norm(d)), 1e-12))
