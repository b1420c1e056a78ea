"""CasADi's own OpenBLAS held to one thread, so that a plan does not depend on the machine.

IPOPT (its linear solver MUMPS) and CasADi's LAPACK-based linear solvers call the OpenBLAS that
CasADi's wheels bundle (``libcasadi-tp-openblas``), not numpy's. Its thread pool is as large as
the machine has cores, and a threaded BLAS sums in an order that depends on its thread count.
IPOPT's iterates follow those sums, so an iteration-bounded solve can converge on one machine
and fail on another: the coupled level of ten Scouts in ``benchmarks/base_planner.py`` failed 4
of its 4 solves with one thread and 3 with two (now 4 with either).

threadpoolctl controls a library it recognises by its file name; CasADi's copy has its own name,
so it gets a controller here (OpenBLAS's, under that name). The limit is set once per process,
when the first NLP solver is built that loads the library (IPOPT's do; Fatrop's do not, so
until then each build looks again, a few milliseconds against its hundred or more), and stays:
only CasADi uses this library, so nothing else is slowed, and numpy's BLAS is left as the user
set it. A CasADi built against another BLAS has no such library and nothing is changed.
"""

from __future__ import annotations

import threadpoolctl

#: Threads CasADi's OpenBLAS may use.
CASADI_BLAS_THREADS = 1


class CasadiOpenBLASController(threadpoolctl.OpenBLASController):
    """threadpoolctl's OpenBLAS controller for the copy CasADi's wheels bundle."""

    internal_api = "casadi_openblas"
    filename_prefixes = ("libcasadi-tp-openblas",)


threadpoolctl.register(CasadiOpenBLASController)

#: Whether this process's CasADi OpenBLAS is held already.
_pinned = False


def pin_casadi_blas() -> None:
    """Hold CasADi's OpenBLAS to :data:`CASADI_BLAS_THREADS` threads, once it is loaded."""
    global _pinned
    if _pinned:
        return
    casadi_blas = threadpoolctl.ThreadpoolController().select(internal_api="casadi_openblas")
    if casadi_blas.lib_controllers:
        casadi_blas.limit(limits=CASADI_BLAS_THREADS)
        _pinned = True
