"""The multi-DOF planar-arm via-point task of Section 5.3.

A planar arm of ``d`` revolute joints (links of length 1/d, base at the origin) starts stretched
along the x-axis (all joint angles zero). Each joint is one DMP; its goal makes the arm a
semicircle whose last link touches the y-axis (first joint π/(2d), the others π/d). The higher
priority is to pass the end-effector through the via-point G = (0.5, 0.5) at t = 300 ms. Eq. 39:

    r_t = Σ_i (d + 1 - i) (0.1 f²_i,t + 0.5 θ̃_iᵀθ̃_i) / Σ_i (d + 1 - i)
    Δr_300ms = 1e8 ‖G - x_300ms‖²,   φ = 0,

with f the DMP acceleration ÿ (as in the 1-DOF tasks, see :mod:`torchpi2.tasks.point`) and
θ̃ = θ / THETA_SCALE (see :mod:`torchpi2.tasks.base`). The θ part is the learners' control cost:
``control_weight`` r_i = w_i / THETA_SCALE² with w_i = (d + 1 - i) / Σ_j (d + 1 - j), so that
½ r_i θ_iᵀθ_i = 0.5 w_i θ̃_iᵀθ̃_i per step.

The end-effector comes from forward kinematics of the robot's URDF (frame ``ee``), computed only
at the via-point's time step for the cost; the whole path and the links (for the figures) only
on request.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP, Trajectory
from torchpi2.robots.kinematics import KinematicChain
from torchpi2.robots.urdf import URDFError, urdf_file
from torchpi2.tasks.base import Task, theta_weight

if TYPE_CHECKING:
    import os

    from matplotlib.figure import Figure

DEFAULT_DOF = 2
"""DOFs of the arm when neither ``dof`` nor ``urdf`` is given."""


def arm_urdf_path(dof: int) -> Path:
    """The shipped ``urdf/planar_arm_{dof}.urdf``, whatever the working directory."""
    return urdf_file(f"planar_arm_{dof}.urdf")


def semicircle_goal(dof: int) -> list[float]:
    """Joint angles that bend a planar arm of ``dof`` equal links into a semicircle.

    The first joint turns by π/(2d), every other by π/d: link i points at (2i - 1) π / (2d), so
    the last link points at π - π/(2d) and the end-effector is back on the y-axis (x = 0) at
    y = 1 / (d sin(π/(2d))).
    """
    return [math.pi / (2 * dof)] + [math.pi / dof] * (dof - 1)


def _serial_links(chain: KinematicChain, tip: str) -> tuple[list[str], list[str]]:
    """Links from the root to ``tip`` and the movable joints between them, root first."""
    by_child = {j.child: j for j in chain.urdf.robot.joints}
    links, joints = [tip], []
    while links[-1] != chain.root:
        joint = by_child[links[-1]]
        if joint.type != "fixed":
            joints.append(joint.name)
        links.append(joint.parent)
    return links[::-1], joints[::-1]


class Arm(Task):
    """Planar ``d``-DOF arm through a via-point (Section 5.3, eq. 39).

    Args:
        dof: number of joints; the robot is ``urdf/planar_arm_{dof}.urdf`` of the repository
            (make others with ``python scripts/make_urdf.py planar-arm --dof N``). Default 2.
        urdf: path of any planar serial chain with an end-effector link ``end_effector`` instead;
            ``dof`` is then its number of movable joints (if ``dof`` is given too, they must
            agree). Joint i of eq. 39 is the i-th movable joint from the root.
        via: via-point G ``(x, y)`` in metres, in the root link's frame.
        via_time: when to pass through G, seconds.
        via_weight: weight of ‖G - x‖² at ``via_time``.
        acceleration_weight: weight of f² = ÿ² in eq. 39 (before the DOF weighting).
        theta_penalty: weight of θ̃ᵀθ̃ in eq. 39 (before the DOF weighting).
        end_effector: name of the end-effector link of the URDF.
        duration, dt, n_basis: of the DMPs.
        dtype, device: of the DMPs and the kinematic chain.

    Raises:
        ValueError: ``dof`` and ``urdf`` disagree, ``dof`` is not a positive integer, or the
            URDF is not usable (:class:`~torchpi2.robots.urdf.URDFError`, naming the file: missing,
            malformed, no ``end_effector`` link, movable joints that do not move it).
    """

    name: ClassVar[str] = "arm"
    default_noise_std: ClassVar[float] = 10.0
    """One value for every d (chosen by ``experiments/arm_noise_sweep.py``: the
    lowest cost after 1000 updates for 2, 10 and 50 DOFs; 20 converges about twice as fast to a
    15-20 % higher cost)."""
    default_updates: ClassVar[int] = 1000
    """The 50-DOF arm settles after about 500 updates with the default noise."""

    def __init__(
        self,
        dof: int | None = None,
        urdf: str | os.PathLike[str] | None = None,
        via: tuple[float, float] = (0.5, 0.5),
        via_time: float = 0.3,
        via_weight: float = 1e8,
        acceleration_weight: float = 0.1,
        theta_penalty: float = 0.5,
        end_effector: str = "ee",
        duration: float = 0.5,
        dt: float = 0.01,
        n_basis: int = 10,
        dtype: torch.dtype = torch.float64,
        device: torch.device | str = "cpu",
    ) -> None:
        if dof is not None and (isinstance(dof, bool) or not isinstance(dof, int) or dof < 1):
            raise ValueError(f"dof must be a positive integer, got {dof!r}")
        if urdf is None:
            dof = DEFAULT_DOF if dof is None else dof
            path = arm_urdf_path(dof)
            if not path.is_file():
                raise URDFError(
                    f"{path}: file not found; there is no {dof}-DOF arm URDF in the repository: "
                    f"generate it with `python scripts/make_urdf.py planar-arm --dof {dof}` "
                    "or give the robot's URDF with urdf=PATH (--urdf PATH)"
                )
        else:
            path = Path(urdf)
        self.urdf_path = path
        self.end_effector_name = end_effector
        self.chain = KinematicChain(path, [end_effector], dtype=dtype, device=device)
        if dof is not None and dof != self.chain.dof:
            raise ValueError(
                f"dof={dof} but the URDF {path} has {self.chain.dof} movable joints; "
                "give one of them or make them agree"
            )
        self.links, joints = _serial_links(self.chain, end_effector)
        if joints != list(self.chain.joint_names):
            others = [j for j in self.chain.joint_names if j not in joints]
            order = list(self.chain.joint_names)
            what = (
                f"the movable joint(s) {others} do not move it"
                if others
                else f"its joints {joints} are not in the chain's order {order}"
            )
            raise URDFError(f"{path}: not a serial chain to {end_effector!r}: {what}")
        d = self.chain.dof
        self.dmp = DMP(
            torch.zeros(d), semicircle_goal(d), duration, dt, n_basis, dtype=dtype, device=device
        )
        kw = {"dtype": dtype, "device": self.dmp.device}
        self.via = torch.tensor([float(v) for v in via], **kw)
        if self.via.shape != (2,):
            raise ValueError(f"via must be a point (x, y), got {via!r}")
        self.via_time, self.via_weight = float(via_time), float(via_weight)
        self.via_index = self.time_index(via_time)
        self.acceleration_weight = float(acceleration_weight)
        self.theta_penalty = float(theta_penalty)
        rank = torch.arange(d, 0, -1, **kw)  # d + 1 - i for i = 1..d
        self.dof_weight = rank / rank.sum()
        """``[d]`` w_i = (d + 1 - i) / Σ_j (d + 1 - j): proximal joints cost more (eq. 39)."""
        self.control_weight = theta_weight(theta_penalty, d, dtype, self.dmp.device) * (
            self.dof_weight
        )
        self._via_step = torch.zeros(self.dmp.n_steps, **kw)
        self._via_step[self.via_index] = 1.0

    # ------------------------------------------------------------------ kinematics

    def end_effector(self, q: Tensor) -> Tensor:
        """End-effector ``(x, y)`` ``[..., 2]`` for joint angles ``q [..., d]`` (FK of the URDF)."""
        return self.chain.positions(q)[..., 0, :2]

    @cached_property
    def link_chain(self) -> KinematicChain:
        """Chain with every link from the root to the end-effector as a frame (for drawing)."""
        return KinematicChain(
            self.urdf_path, self.links, dtype=self.chain.dtype, device=self.chain.device
        )

    def link_positions(self, q: Tensor) -> Tensor:
        """``[..., L, 2]`` origins of the links from the root to the end-effector (the arm's
        polyline, end-effector last) for ``q [..., d]``."""
        return self.link_chain.positions(q)[..., :2]

    # ------------------------------------------------------------------------ cost

    def cost(self, trajectory: Trajectory) -> Tensor:
        acc = trajectory.acceleration.square()  # [..., T, d]
        q = self.acceleration_weight * (acc * self.dof_weight).sum(-1)  # [..., T]
        x = self.end_effector(trajectory.position[..., self.via_index, :])  # [..., 2]
        miss = (x - self.via).square().sum(-1)
        return q + self.via_weight * miss[..., None] * self._via_step

    # --------------------------------------------------------------------- logging

    def describe(self) -> dict[str, float | int | str]:
        via = ", ".join(f"{float(v):g}" for v in self.via)
        return {
            **super().describe(),
            "urdf": str(self.urdf_path),
            "via": f"({via})",
            "via_time": self.via_time,
        }

    def figure(self, trajectories: Mapping[str, Trajectory]) -> Figure:
        """End-effector paths of the roll-outs (``[T, d]`` each) with G, and a stroboscopic
        sketch of the arm along the last one (as Figure 3b,d,f)."""
        from torchpi2.plots import arm_paths

        start = self.dmp.y0[None]
        with torch.no_grad():
            arms = {
                label: self.link_positions(torch.cat([start, r.position.detach()]))
                for label, r in trajectories.items()
            }
        return arm_paths(
            {label: a[:, -1] for label, a in arms.items()},
            via=tuple(float(v) for v in self.via),
            arm=next(reversed(arms.values())) if arms else None,
            title=f"{self.dmp.dof}-DOF arm",
        )
