"""Robots: URDF files and checks, kinematic chains, inverse kinematics, the URDF generators and the
quadruped's MuJoCo world.

- :mod:`torchpi2.robots.urdf`: locating the shipped URDFs (:func:`urdf_file`) and loading a URDF
  with yourdfpy, every problem a :class:`URDFError` naming the file;
- :mod:`torchpi2.robots.kinematics`: batched, differentiable forward kinematics and the analytic
  Jacobian (:class:`KinematicChain`, on pytorch-kinematics);
- :mod:`torchpi2.robots.ik`: batched damped-least-squares inverse kinematics;
- :mod:`torchpi2.robots.planar_arm` and :mod:`torchpi2.robots.quadruped`: the generators of the
  shipped URDFs (and the quadruped's constants);
- :mod:`torchpi2.robots.physics` and :mod:`torchpi2.robots.render`: the quadruped's MuJoCo gap
  world with batched roll-outs, and headless rendering (imported on their own: they load MuJoCo).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from torchpi2.robots.ik import inverse_kinematics, position_error
    from torchpi2.robots.kinematics import KinematicChain, planar_positions
    from torchpi2.robots.planar_arm import planar_arm_urdf
    from torchpi2.robots.urdf import URDFError, load_urdf, urdf_dir, urdf_file

_HOMES = {
    "inverse_kinematics": "ik",
    "position_error": "ik",
    "KinematicChain": "kinematics",
    "planar_positions": "kinematics",
    "planar_arm_urdf": "planar_arm",
    "URDFError": "urdf",
    "load_urdf": "urdf",
    "urdf_dir": "urdf",
    "urdf_file": "urdf",
}
"""The module of each name, imported on first use: importing one robot module (say the URDF
lookup of ``--list-robots``) loads no other."""


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)


__all__ = [
    "KinematicChain",
    "URDFError",
    "inverse_kinematics",
    "load_urdf",
    "planar_arm_urdf",
    "planar_positions",
    "position_error",
    "urdf_dir",
    "urdf_file",
]
