"""Plans do not depend on the machine: no time limit inside Fatrop or IPOPT, the same plan bit
for bit whether the machine is idle or busy, in another process, and whatever the solvers shared
between planners solved before."""

from __future__ import annotations

import multiprocessing as mp
import subprocess
import sys
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

import numpy as np
import pytest
import threadpoolctl

from qpcoord.planning import nlp
from qpcoord.planning.nlp import LevelPlanner, fatrop_options, ipopt_options
from qpcoord.planning.problem import Obstacles, PlannerSettings, reference_path
from qpcoord.planning.threads import CASADI_BLAS_THREADS
from qpcoord.robots.catalog import CATALOG
from tests.conftest import ROOT

H, KNOTS, SHIFT = 0.1, 40, 5
BOUNDS = np.array([-5.0, -5.0, 5.0, 5.0])


def level_plans() -> np.ndarray:
    """Four bases crossing through the centre, a cold solve and three warm replans."""
    models = tuple(CATALOG[m] for m in ("bullwinkle", "scout2", "peoplebot", "scout2"))
    angles = 2 * np.pi * np.arange(4) / 4 + 0.3
    states = np.stack([3 * np.cos(angles), 3 * np.sin(angles), angles + np.pi], axis=1)
    goals = -states[:, :2]
    controls = np.zeros((4, 2))
    planner = LevelPlanner(models, H, BOUNDS, PlannerSettings(knots=KNOTS, obstacle_slots=1))
    t = np.arange(KNOTS + 1) * H
    out = []
    for replan in range(4):
        t0 = replan * SHIFT * H
        crossing = Obstacles((np.array([-3.0, 0.5]) + 0.4 * (t0 + t)[:, None] * [1, 0])[None],
                             np.array([0.3]))  # fmt: skip
        refs = np.stack([
            reference_path(np.stack([s[:2], g]), 0.8 * m.v_max_mps, H, KNOTS)
            for s, g, m in zip(states, goals, models, strict=True)
        ])  # fmt: skip
        plans, stats = planner.solve(t0, states, controls, refs, np.zeros(4), np.zeros(4), crossing)
        assert plans is not None, stats
        out.append(np.stack([p.states for p in plans]))
        states = np.array([p.state_at(t0 + SHIFT * H) for p in plans])
        controls = np.array([p.input_at(t0 + SHIFT * H) for p in plans])
    return np.stack(out)


def _spin(seconds: float) -> None:
    end = time.perf_counter() + seconds
    x = 0.0
    while time.perf_counter() < end:
        x += 1.0


@contextmanager
def busy_machine(workers: int = 2, seconds: float = 120.0) -> Iterator[None]:
    procs = [mp.get_context("spawn").Process(target=_spin, args=(seconds,)) for _ in range(workers)]
    for p in procs:
        p.start()
    try:
        yield
    finally:
        for p in procs:
            p.terminate()
            p.join()


def test_the_solvers_are_bounded_by_iterations_never_by_time() -> None:
    settings = PlannerSettings()
    ipopt = [ipopt_options(settings, warm=warm) for warm in (False, True)]
    fatrop = [fatrop_options(settings, [], warm=warm) for warm in (False, True)]
    for options in (*ipopt, *fatrop, *[f["fatrop"] for f in fatrop]):
        assert not [k for k in options if "time" in k and k != "print_time"], options
        assert not [k for k in options if "cpu" in k.lower()], options
    assert all(0 < i["ipopt.max_iter"] <= 1000 for i in ipopt)
    assert all(0 < f["fatrop"]["max_iter"] <= 1000 for f in fatrop)


def test_the_same_plans_idle_and_on_a_busy_machine() -> None:
    idle = level_plans()
    with busy_machine():
        busy = level_plans()
    assert np.array_equal(idle, busy)


def test_the_same_plans_in_another_process() -> None:
    here = level_plans()
    code = (
        "import sys, numpy as np; sys.path.insert(0, '.');"
        "from tests.planning.test_determinism import level_plans;"
        "sys.stdout.buffer.write(level_plans().tobytes())"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, timeout=300)
    assert proc.returncode == 0, proc.stderr.decode()[-2000:]
    there = np.frombuffer(proc.stdout, dtype=here.dtype).reshape(here.shape)
    assert np.array_equal(here, there)


def test_planners_of_one_shape_share_their_solvers_and_the_plans_do_not_change(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A planner takes the NLP and solvers built for a planner of the same shape before it in
    its thread; one of another shape (more slots), or in another thread, gets its own. The
    plans are those of planners that each build their own, bit for bit, though the shared
    solvers have solved other problems first (a solver whose output depended on its earlier
    solves would fail this)."""
    models = (CATALOG["scout2"],)
    first = LevelPlanner(models, H, BOUNDS, PlannerSettings(knots=KNOTS, obstacle_slots=1))
    same = LevelPlanner(models, H, BOUNDS, PlannerSettings(knots=KNOTS, obstacle_slots=1))
    wider = LevelPlanner(models, H, BOUNDS, PlannerSettings(knots=KNOTS, obstacle_slots=2))
    assert same._warm is first._warm and same._cold is first._cold and same._hard is first._hard
    assert wider._warm is not first._warm and wider._hard is not first._hard
    # Another thread (a Dask worker's second run at the same time) builds its own.
    with ThreadPoolExecutor(1) as pool:
        elsewhere = pool.submit(LevelPlanner, models, H, BOUNDS, first.settings).result()
    assert elsewhere._warm is not first._warm

    level_plans()  # the shared solvers solve four problems ...
    shared = level_plans()  # ... before a new planner takes them
    with monkeypatch.context() as m:
        m.setattr(nlp, "_shared", lambda shape, part, build: build())
        own = level_plans()
    assert np.array_equal(shared, own)


def test_casadis_blas_is_held_to_one_thread_once_a_planner_is_built() -> None:
    """IPOPT's sums, and so its iterations, must not depend on the machine's core count."""
    models = (CATALOG["scout2"],)
    LevelPlanner(models, H, BOUNDS, PlannerSettings(knots=10, nlp_solver="ipopt"))
    infos = threadpoolctl.threadpool_info()
    casadi_blas = [info for info in infos if info["internal_api"] == "casadi_openblas"]
    if not casadi_blas:
        pytest.skip("this CasADi is built against another BLAS")
    assert [info["num_threads"] for info in casadi_blas] == [CASADI_BLAS_THREADS]
