"""A LittleDog-sized quadruped: URDF generator and robot constants.

The robot is our own design with LittleDog-like proportions (the paper's Section 5.4 robot dog):
a 0.20 m box torso (x forward, y left, z up), four legs with three revolute joints each
(hip abduction about x, hip flexion about y, knee about y), cylinder thighs and shanks of
0.09 m, sphere feet on fixed ``*_foot`` links and a fixed ``nose`` link at the front tip of the
torso. Total mass 2.68 kg. Masses and inertias are computed from the primitive shapes.

Sign conventions (all joint axes are written explicitly in the URDF):

- hip abduction, axis +x: a positive angle swings the foot towards +y (outwards on the left legs,
  inwards on the right legs).
- hip flexion and knee, axis +y: a positive angle swings the leg below the joint backwards (-x).
  In the stand pose the thigh points down and back and the knee bends forwards
  (knee angle negative), so all four knees point backwards.

Regenerate the checked-in file with ``python -m torchpi2.quadruped urdf/quadruped.urdf``.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

LEG_NAMES: tuple[str, ...] = ("front_left", "front_right", "hind_left", "hind_right")
"""Leg order used everywhere (joint vectors, actuators, foot tensors)."""

JOINT_SUFFIXES: tuple[str, ...] = ("hip_abd", "hip_flex", "knee")
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{j}" for leg in LEG_NAMES for j in JOINT_SUFFIXES)
"""The 12 actuated joints: leg-major, ``(hip_abd, hip_flex, knee)`` per leg."""

FOOT_LINKS: tuple[str, ...] = tuple(f"{leg}_foot" for leg in LEG_NAMES)
TORSO_LINK = "torso"
NOSE_LINK = "nose"

# Geometry [m].
TORSO_SIZE: tuple[float, float, float] = (0.20, 0.10, 0.05)
"""Torso box edge lengths (x, y, z) [m]."""
HIP_X = 0.09
"""Hip abduction joints sit at x = ±HIP_X in the torso frame [m]."""
HIP_Y = 0.05
"""Hip abduction joints sit at y = ±HIP_Y in the torso frame [m] (the torso's side faces)."""
HIP_LINK_Y = 0.02
"""Lateral offset from the abduction joint to the flexion joint (outwards) [m]."""
THIGH_LENGTH = 0.09
"""Hip-flexion axis to knee axis [m]."""
SHANK_LENGTH = 0.09
"""Knee axis to foot-sphere centre [m]."""
FOOT_RADIUS = 0.012
THIGH_RADIUS = 0.012
SHANK_RADIUS = 0.008
HIP_LINK_RADIUS = 0.018
HIP_LINK_LENGTH = 0.04
NOSE_X = TORSO_SIZE[0] / 2
"""The nose frame is at (NOSE_X, 0, 0) in the torso frame: the front tip of the torso [m]."""

# Masses [kg].
TORSO_MASS = 1.6
HIP_LINK_MASS = 0.08
THIGH_MASS = 0.12
SHANK_MASS = 0.05
FOOT_MASS = 0.02
TOTAL_MASS = TORSO_MASS + 4 * (HIP_LINK_MASS + THIGH_MASS + SHANK_MASS + FOOT_MASS)
"""2.68 kg."""

# Joint limits: (lower [rad], upper [rad], effort [N·m], velocity [rad/s]). MuJoCo ignores URDF
# velocity limits; torchpi2.physics turns effort / velocity into back-EMF damping (0.12 N·m·s/rad).
JOINT_LIMITS: dict[str, tuple[float, float, float, float]] = {
    "hip_abd": (-0.6, 0.6, 3.0, 25.0),
    "hip_flex": (-1.6, 1.6, 3.0, 25.0),
    "knee": (-2.6, 0.0, 3.0, 25.0),
}
JOINT_DAMPING = 0.01
"""Viscous joint damping written to ``<dynamics damping>`` [N·m·s/rad]."""

STAND_HIP_FLEX = 0.6
"""Stand pose: hip flexion [rad] (thigh 0.6 rad back from vertical)."""
STAND_KNEE = -1.2
"""Stand pose: knee [rad]; with ``-2 * STAND_HIP_FLEX`` each foot is right below its hip."""
STAND_POSE: tuple[float, ...] = (0.0, STAND_HIP_FLEX, STAND_KNEE) * 4
"""Stand pose as a 12-vector in :data:`JOINT_NAMES` order [rad]."""

STAND_FOOT_DEPTH = THIGH_LENGTH * math.cos(STAND_HIP_FLEX) + SHANK_LENGTH * math.cos(
    STAND_HIP_FLEX + STAND_KNEE
)
"""Vertical distance from hip axis (torso centre height) down to a foot-sphere centre in the
stand pose, ≈ 0.1486 m."""
STAND_HEIGHT = STAND_FOOT_DEPTH + FOOT_RADIUS
"""Torso-centre height above flat ground in the stand pose, ≈ 0.1606 m."""


def leg_signs(leg: str) -> tuple[float, float]:
    """Return ``(sx, sy)``: +1 for front/left, -1 for hind/right."""
    sx = 1.0 if leg.startswith("front") else -1.0
    sy = 1.0 if leg.endswith("left") else -1.0
    return sx, sy


def stand_foot_positions() -> tuple[tuple[float, float, float], ...]:
    """Foot-sphere centres in the torso frame in the stand pose [m], in :data:`LEG_NAMES` order."""
    out = []
    for leg in LEG_NAMES:
        sx, sy = leg_signs(leg)
        out.append((sx * HIP_X, sy * (HIP_Y + HIP_LINK_Y), -STAND_FOOT_DEPTH))
    return tuple(out)


@dataclass(frozen=True)
class _Inertia:
    mass: float
    ixx: float
    iyy: float
    izz: float

    def xml(self, xyz: str = "0 0 0") -> str:
        return (
            f'    <inertial>\n      <origin xyz="{xyz}" rpy="0 0 0"/>\n'
            f'      <mass value="{self.mass:.6g}"/>\n'
            f'      <inertia ixx="{self.ixx:.6g}" ixy="0" ixz="0" iyy="{self.iyy:.6g}" iyz="0" '
            f'izz="{self.izz:.6g}"/>\n    </inertial>\n'
        )


def _box(m: float, a: float, b: float, c: float) -> _Inertia:
    """Solid box with edges a, b, c along x, y, z."""
    return _Inertia(m, m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12)


def _cylinder_z(m: float, r: float, h: float) -> _Inertia:
    """Solid cylinder of radius r and length h along z."""
    i_side = m * (3 * r * r + h * h) / 12
    return _Inertia(m, i_side, i_side, m * r * r / 2)


def _cylinder_x(m: float, r: float, h: float) -> _Inertia:
    """Solid cylinder of radius r and length h along x."""
    c = _cylinder_z(m, r, h)
    return _Inertia(m, c.izz, c.ixx, c.ixx)


def _sphere(m: float, r: float) -> _Inertia:
    i = 2 * m * r * r / 5
    return _Inertia(m, i, i, i)


def _link(name: str, inertia: _Inertia | None, geom: str, xyz: str, rpy: str = "0 0 0") -> str:
    shape = (
        f'      <origin xyz="{xyz}" rpy="{rpy}"/>\n      <geometry>\n        {geom}\n'
        f"      </geometry>\n"
    )
    body = f'  <link name="{name}">\n'
    if inertia is not None:
        body += inertia.xml(xyz)
    if geom:
        body += f"    <visual>\n{shape}    </visual>\n    <collision>\n{shape}    </collision>\n"
    return body + "  </link>\n"


def _joint(name: str, kind: str, parent: str, child: str, xyz: str, axis: str = "") -> str:
    out = (
        f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n'
        f'    <child link="{child}"/>\n    <origin xyz="{xyz}" rpy="0 0 0"/>\n'
    )
    if kind == "revolute":
        suffix = name.split("_", 2)[2]
        lo, hi, effort, vel = JOINT_LIMITS[suffix]
        out += (
            f'    <axis xyz="{axis}"/>\n'
            f'    <limit lower="{lo}" upper="{hi}" effort="{effort}" velocity="{vel}"/>\n'
            f'    <dynamics damping="{JOINT_DAMPING}" friction="0"/>\n'
        )
    return out + "  </joint>\n"


def quadruped_urdf() -> str:
    """Return the quadruped URDF as a string (no XML namespace; every joint has ``<axis>``).

    Links: ``torso``, ``nose`` (fixed, massless), and per leg ``{leg}_hip``, ``{leg}_thigh``,
    ``{leg}_shank``, ``{leg}_foot`` (fixed sphere). Joints: :data:`JOINT_NAMES` (revolute) plus
    fixed ``nose_joint`` and ``{leg}_foot_joint``.
    """
    ax, ay, az = TORSO_SIZE
    parts = ['<?xml version="1.0"?>\n<robot name="quadruped">\n']
    parts.append(
        _link(TORSO_LINK, _box(TORSO_MASS, ax, ay, az), f'<box size="{ax} {ay} {az}"/>', "0 0 0")
    )
    parts.append(_link(NOSE_LINK, None, "", "0 0 0"))
    parts.append(_joint("nose_joint", "fixed", TORSO_LINK, NOSE_LINK, f"{NOSE_X} 0 0"))
    for leg in LEG_NAMES:
        sx, sy = leg_signs(leg)
        hip, thigh, shank, foot = (f"{leg}_{s}" for s in ("hip", "thigh", "shank", "foot"))
        hip_geom = f'<cylinder radius="{HIP_LINK_RADIUS}" length="{HIP_LINK_LENGTH}"/>'
        parts.append(
            _link(
                hip,
                _cylinder_x(HIP_LINK_MASS, HIP_LINK_RADIUS, HIP_LINK_LENGTH),
                hip_geom,
                f"0 {sy * HIP_LINK_Y} 0",
                rpy=f"0 {math.pi / 2:.9f} 0",
            )
        )
        parts.append(
            _link(
                thigh,
                _cylinder_z(THIGH_MASS, THIGH_RADIUS, THIGH_LENGTH),
                f'<cylinder radius="{THIGH_RADIUS}" length="{THIGH_LENGTH}"/>',
                f"0 0 {-THIGH_LENGTH / 2}",
            )
        )
        parts.append(
            _link(
                shank,
                _cylinder_z(SHANK_MASS, SHANK_RADIUS, SHANK_LENGTH),
                f'<cylinder radius="{SHANK_RADIUS}" length="{SHANK_LENGTH}"/>',
                f"0 0 {-SHANK_LENGTH / 2}",
            )
        )
        parts.append(
            _link(
                foot, _sphere(FOOT_MASS, FOOT_RADIUS), f'<sphere radius="{FOOT_RADIUS}"/>', "0 0 0"
            )
        )
        parts.append(
            _joint(
                f"{leg}_hip_abd",
                "revolute",
                TORSO_LINK,
                hip,
                f"{sx * HIP_X} {sy * HIP_Y} 0",
                "1 0 0",
            )
        )
        parts.append(
            _joint(f"{leg}_hip_flex", "revolute", hip, thigh, f"0 {sy * HIP_LINK_Y} 0", "0 1 0")
        )
        parts.append(
            _joint(f"{leg}_knee", "revolute", thigh, shank, f"0 0 {-THIGH_LENGTH}", "0 1 0")
        )
        parts.append(_joint(f"{leg}_foot_joint", "fixed", shank, foot, f"0 0 {-SHANK_LENGTH}"))
    parts.append("</robot>\n")
    return "".join(parts)


def write_urdf(path: str) -> None:
    """Write :func:`quadruped_urdf` to ``path``."""
    with open(path, "w", encoding="utf-8") as f:
        f.write(quadruped_urdf())


if __name__ == "__main__":
    write_urdf(sys.argv[1] if len(sys.argv) > 1 else "urdf/quadruped.urdf")
