"""The robot catalog: the four robots of the paper, as planar footprints with drive limits.

Numbers and their sources (rounded; the paper gives none, so they come from the makers' data
sheets as archived for these 2000s-era robots):

* **bullwinkle** -- CMU's mobile manipulator (paper Fig. 1): a skid-steered base carrying a
  five-joint arm. Base footprint radius 0.45 m and ~0.5 m/s top speed (docs/design.md); track
  width 0.50 m, wheel-speed bound 0.6 m/s. Height of the base body 0.55 m; the arm reaches
  ~1 m, its joints up to 1 rad/s (a conservative bound for a light arm moving near people).
* **xavier** -- CMU's Xavier on an RWI B24 synchro-drive base: 24 in (0.61 m) diameter, ~0.9 m
  tall, ~0.6 m/s. Synchro-drive steers all wheels together, so the base moves in any direction:
  holonomic for planning.
* **scout2** -- Nomad Super Scout II: 41 cm (0.41 m) diameter, 35 cm tall, differential drive,
  ~1.0 m/s top speed.
* **peoplebot** -- ActivMedia PeopleBot DX: 47 x 38 cm body, modelled as a disc of radius 0.30 m
  (it covers the rectangle's half-diagonal 0.30 m), ~1.1 m tall, ~0.8 m/s.

Turn-rate and acceleration limits are conservative values for indoor operation at these speeds.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

from qpcoord.robots.model import BULLWINKLE_MJCF, MJCF_SUFFIX, Drive, RobotModel

CATALOG: dict[str, RobotModel] = {
    "bullwinkle": RobotModel(
        name="bullwinkle",
        drive=Drive.SKID_STEER,
        radius_m=0.45,
        height_m=0.55,
        v_max_mps=0.5,
        omega_max_radps=1.2,
        a_max_mps2=0.8,
        alpha_max_radps2=3.0,
        track_m=0.50,
        wheel_speed_max_mps=0.6,
        arm_dof=5,
        arm_speed_max_radps=1.0,
        mjcf=BULLWINKLE_MJCF,
    ),
    "xavier": RobotModel(
        name="xavier",
        drive=Drive.HOLONOMIC,
        radius_m=0.305,
        height_m=0.9,
        v_max_mps=0.6,
        omega_max_radps=1.5,
        a_max_mps2=1.5,
        alpha_max_radps2=3.0,
    ),
    "scout2": RobotModel(
        name="scout2",
        drive=Drive.DIFFERENTIAL,
        radius_m=0.205,
        height_m=0.35,
        v_max_mps=1.0,
        omega_max_radps=2.0,
        a_max_mps2=1.5,
        alpha_max_radps2=6.0,
        track_m=0.34,
    ),
    "peoplebot": RobotModel(
        name="peoplebot",
        drive=Drive.DIFFERENTIAL,
        radius_m=0.30,
        height_m=1.1,
        v_max_mps=0.8,
        omega_max_radps=1.5,
        a_max_mps2=1.2,
        alpha_max_radps2=4.0,
        track_m=0.33,
    ),
}


def get_model(name: str) -> RobotModel:
    """A catalog model by name, or a user's manipulator by the path of its MJCF file.

    A user MJCF follows ``bullwinkle.xml``'s conventions (base slide x, slide y, hinge yaw in
    nested bodies, then the arm joints; control points as sites ``cp_*`` sized by their radius,
    ``cp_base`` the base and ``cp_ee`` the end effector). Its footprint radius is ``cp_base``'s;
    its base limits and height are Bullwinkle's. Raises ``KeyError`` for an unknown name.
    """
    if name.endswith(MJCF_SUFFIX):
        from qpcoord.robots.manipulator import mjcf_model

        return mjcf_model(Path(name).resolve(), CATALOG["bullwinkle"])
    try:
        return CATALOG[name]
    except KeyError:
        known = ", ".join(sorted(CATALOG))
        raise KeyError(
            f"unknown model {name!r} (known: {known}, or the path of an MJCF file)"
        ) from None


def robot_model(
    name: str, drive: str | None = None, limits: Mapping[str, float] | None = None
) -> RobotModel:
    """The model of a scenario robot: its catalog or MJCF model, with its drive and limits
    (``RobotModel`` field names) overridden."""
    model = get_model(name)
    if drive is not None:
        model = replace(model, drive=Drive(drive))
    return replace(model, **dict(limits)) if limits else model  # type: ignore[arg-type]
