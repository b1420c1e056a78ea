r"""Custom mink tasks for the manipulator's chord QP: soft repulsion and the end-effector line.

Both are linear in the step ``delta`` and use world-frame control-point Jacobians
``J_i = d p_i / d q`` (MuJoCo ``mj_jacSite``).

* :class:`RepulsionTask` -- for every active pair ``k`` (control point ``i`` within ``d_r`` of
  an obstacle, unit normal ``n_k``) the error ``e_k = d_k - d_r`` and Jacobian ``n_k^T J_i``:
  ``½ k_r |n^T J delta + (d - d_r)|^2`` (cost ``sqrt(k_r)``), whose gradient at ``delta = 0`` is
  ``-k_r (d_r - d) J^T n = -J^T rf``: paper Eq. 3 through ``J^T``.
* :class:`EndEffectorLineTask` -- ``e = E (p_ee - a)`` with ``E`` (2x3) spanning the plane
  orthogonal to the line's direction, Jacobian ``E J_ee``. Passed to ``solve_ik`` as a
  constraint, ``E (p_ee + J_ee delta - a) = 0``: the end effector stays on its line exactly
  (to first order per step), where the force method only approximates it with a large
  ``k_c,ee``.

The constraint is the line linearised at the step's start, so a step ``dq`` leaves the end
effector ``O(|dq|^2)`` off it; :class:`LineHold` iterates mink QPs with the line as their only
constraint until it holds to ``1e-9`` m within the joint limits and the step bound.
"""

from __future__ import annotations

import mink
import mujoco
import numpy as np

from qpcoord.geometry import Array


def site_jacobian(configuration: mink.Configuration, site: str) -> Array:
    """World-frame translational Jacobian of a site: (3, nv)."""
    model, data = configuration.model, configuration.data
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, None, model.site(site).id)
    return jacp


class RepulsionTask(mink.Task):
    """Soft repulsion of the active (control point, obstacle) pairs, linearised."""

    def __init__(self, k_r: float) -> None:
        super().__init__(cost=np.zeros(0), gain=1.0)
        self.k_r = k_r
        self.sites: list[str] = []
        self.normals = np.zeros((0, 3))
        self.clearances = np.zeros(0)
        self.ranges = np.zeros(0)

    def set_pairs(self, sites: list[str], normals: Array, clearances: Array, ranges: Array) -> None:
        self.sites, self.normals, self.clearances, self.ranges = sites, normals, clearances, ranges
        self.cost = np.full(len(sites), np.sqrt(self.k_r))

    def compute_error(self, configuration: mink.Configuration) -> Array:
        return np.asarray(self.clearances - self.ranges)

    def compute_jacobian(self, configuration: mink.Configuration) -> Array:
        if not self.sites:
            return np.zeros((0, configuration.model.nv))
        return np.stack(
            [
                n @ site_jacobian(configuration, s)
                for s, n in zip(self.sites, self.normals, strict=True)
            ]
        )


class EndEffectorLineTask(mink.Task):
    """Keep a site on the line through ``start`` along ``direction``."""

    def __init__(self, site: str, start: Array, end: Array) -> None:
        super().__init__(cost=np.ones(2), gain=1.0)
        self.site = site
        self.start = np.asarray(start, dtype=float)
        u = np.asarray(end, dtype=float) - self.start
        u = u / np.linalg.norm(u)
        # Two unit vectors orthogonal to the line and to each other.
        helper = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        e1 = np.cross(u, helper)
        e1 /= np.linalg.norm(e1)
        self.E = np.stack([e1, np.cross(u, e1)])

    def compute_error(self, configuration: mink.Configuration) -> Array:
        p = configuration.data.site_xpos[configuration.model.site(self.site).id]
        return np.asarray(self.E @ (p - self.start))

    def compute_jacobian(self, configuration: mink.Configuration) -> Array:
        return np.asarray(self.E @ site_jacobian(configuration, self.site))
