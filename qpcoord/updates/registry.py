"""The one registry of chord updates: a name gives the planar and the manipulator update.

``force`` is the paper's reference (Eq. 2, Eq. 3, Jᵀf); ``qp`` the QP reformulation (a sparse
chord QP for planar chords, mink QPs for a manipulator). A new method is one file in
:mod:`qpcoord.updates` and one row of :data:`REGISTRY` (see ``docs/extending.md``). The QP
modules, and MuJoCo with them, are imported only when a ``qp`` update is built.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from qpcoord.errors import UnsupportedError
from qpcoord.geometry import Array
from qpcoord.scenario.schema import Method
from qpcoord.updates.force import ArmForceUpdate, ForceUpdate
from qpcoord.updates.protocol import ArmChordUpdate, ChordUpdate

if TYPE_CHECKING:
    from qpcoord.robots.manipulator import Manipulator


@dataclass(frozen=True)
class ArmOptions:
    """What a manipulator's update is built with beyond the method's settings.

    ``frozen_base``: the base coordinates are the executed base pose (parts application);
    ``ee_line``: the end effector's start-goal segment, to be held exactly, or ``None``.
    """

    frozen_base: bool = False
    ee_line: tuple[Array, Array] | None = None


@dataclass(frozen=True)
class UpdateMethod:
    """How one method builds its updates: one per robot (a QP update keeps a warm solver)."""

    planar: Callable[[Method], ChordUpdate]
    arm: Callable[[Method, Manipulator, ArmOptions], ArmChordUpdate]


def _qp_planar(method: Method) -> ChordUpdate:
    from qpcoord.updates.qp import QpSettings, QpUpdate

    settings = QpSettings(
        mu=method.mu,
        trust_region_m=method.trust_region,
        d_safe_m=method.d_safe,
        coupling=method.qp_coupling,
        tangent_damping=method.qp_tangent_damping,
    )
    return QpUpdate(settings, method.qp_solver)


def _qp_arm(method: Method, arm: Manipulator, options: ArmOptions) -> ArmChordUpdate:
    from qpcoord.updates.qp.arm import ArmQpUpdate

    return ArmQpUpdate(
        arm,
        mu=method.mu,
        trust_region=method.trust_region,
        ee_line=options.ee_line,
        solver=method.qp_solver,
        frozen_base=options.frozen_base,
    )


REGISTRY: dict[str, UpdateMethod] = {
    "force": UpdateMethod(
        planar=lambda method: ForceUpdate(),
        arm=lambda method, arm, options: ArmForceUpdate(arm, frozen_base=options.frozen_base),
    ),
    "qp": UpdateMethod(planar=_qp_planar, arm=_qp_arm),
}

UPDATES: tuple[str, ...] = tuple(REGISTRY)


def update_method(name: str) -> UpdateMethod:
    """The registry row of ``name``; an unknown name is a clear error."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise UnsupportedError(f"unknown update {name!r} (known: {', '.join(UPDATES)})") from None


def make_update(name: str, method: Method) -> ChordUpdate:
    """A fresh planar chord update by name."""
    return update_method(name).planar(method)


def make_arm_update(
    name: str, method: Method, arm: Manipulator, options: ArmOptions | None = None
) -> ArmChordUpdate:
    """A fresh manipulator chord update by name."""
    return update_method(name).arm(method, arm, options or ArmOptions())
