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

Any serial chain in 3-D works the same way ("your own robot"): name its tool link (``ee``), give
G in 3-D (``via``), a start posture and a goal in joint space or as a point that inverse
kinematics reaches (``goal_xyz``). The DOFs are the movable joints on the path from the root to
the end-effector; other branches (fingers, sensors) do not move it and are left out. Joint
limits of the URDF are penalised: ``limit_weight`` Σ_i e²_i,t per time step, with e the distance
of joint i outside [lower, upper] (zero inside them; continuous joints have no limits). The
roll-out itself is not clamped, so the learner sees what it asked for and what that costs. The
paper's arms (chosen by ``dof``, without ``urdf``) have no joint limits in Section 5.3, and their
±π limits in the URDF are not penalised by default: the reproduction stays the paper's task.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP, Trajectory
from torchpi2.options import NON_NEGATIVE, POSITIVE, POSITIVE_INT, Numbers, Option
from torchpi2.robots.ik import reach_goal
from torchpi2.robots.kinematics import KinematicChain
from torchpi2.robots.urdf import URDFError, find_urdf, load_urdf, urdf_file
from torchpi2.tasks.arm_urdf import _end_effector_link, _reach, _serial_links
from torchpi2.tasks.base import Task, theta_weight

if TYPE_CHECKING:
    import os

    import yourdfpy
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


LIMIT_WEIGHT = 1e8
"""Default weight of the squared joint-limit excursion per time step for a robot's URDF."""

IK_TOLERANCE = 1e-4
"""Largest inverse-kinematics residual [m] at which ``goal_xyz`` counts as reached."""
IK_RESTARTS = 20
"""Start postures of the goal's inverse kinematics: the start posture and 19 random ones within
the joint limits (:func:`~torchpi2.robots.ik.reach_goal`); the solution nearest the start wins."""


def _vector(name: str, values: Sequence[float], size: int | tuple[int, ...], **kw) -> Tensor:
    """``values`` as a 1-D tensor of finite numbers, one of ``size`` long, or a ValueError."""
    sizes = (size,) if isinstance(size, int) else size
    if isinstance(values, (int, float)):
        values = [values]
    try:
        out = torch.tensor([float(v) for v in values], **kw)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of numbers, got {values!r}") from None
    if out.numel() not in sizes:
        want = " or ".join(str(n) for n in sizes)
        raise ValueError(f"{name} must have {want} values, got {out.numel()}: {values!r}")
    if not bool(out.isfinite().all()):
        raise ValueError(f"{name} must be finite numbers, got {values!r}")
    return out


class Arm(Task):
    """A ``d``-DOF arm through a via-point (Section 5.3, eq. 39), planar or in 3-D.

    Args:
        dof: number of joints; the robot is ``urdf/planar_arm_{dof}.urdf`` of the repository
            (make others with ``python scripts/make_urdf.py planar-arm --dof N``). Default 2.
        urdf: path of any serial-chain robot instead (branches off the path to the
            end-effector are allowed); ``dof`` is then its number of movable joints from the
            root to the end-effector (if ``dof`` is given too, they must agree). Joint i of
            eq. 39 is the i-th of them from the root, in URDF order.
        via: via-point G in metres, in the root link's frame: ``(x, y, z)``, or ``(x, y)`` for an
            arm whose end-effector moves in a plane z = const (then only x and y count).
        via_time: when to pass through G, seconds.
        via_weight: weight of ‖G - x‖² at ``via_time``.
        acceleration_weight: weight of f² = ÿ² in eq. 39 (before the DOF weighting).
        theta_penalty: weight of θ̃ᵀθ̃ in eq. 39 (before the DOF weighting).
        ee: name of the end-effector link; default ``ee`` if the URDF has that link.
        start_joints: start posture ``[d]`` (rad, or m for prismatic joints); default zeros
            clamped into the joint limits. Must lie within the limits.
        goal_joints: goal posture ``[d]``, within the limits.
        goal_xyz: goal as an end-effector position ``(x, y, z)``, solved once by
            :func:`~torchpi2.robots.ik.reach_goal` from the start posture and
            :data:`IK_RESTARTS` - 1 random ones within the limits, the solution nearest the
            start posture (the residual is :attr:`goal_residual`). Without ``goal_joints`` and
            ``goal_xyz`` the goal is the semicircle of :func:`semicircle_goal`, clamped into the
            limits.
        limit_weight: weight of the squared excursion outside the joint limits per time step
            (penalised, not clamped; 0 switches it off). Default :data:`LIMIT_WEIGHT` for a
            URDF given by ``urdf``, 0 for the paper's arms chosen by ``dof`` (Section 5.3 has no
            joint limits).
        duration, dt, n_basis: of the DMPs.
        dtype, device: of the DMPs and the kinematic chain.

    Each joint's DMP has the amplitude g - y₀ of eq. 31, except a joint whose goal equals its
    start: it would get no forcing term at all, so it gets amplitude 1.

    Raises:
        ValueError: ``dof`` and ``urdf`` disagree, ``dof`` is not a positive integer, a posture
            or point has the wrong length, is not finite or lies outside the limits, the goal is
            unreachable (the message gives the IK residual and the chain's reach), or the URDF
            is not usable (:class:`~torchpi2.robots.urdf.URDFError`, naming the file: missing,
            malformed, no such end-effector link, no movable joint moves it).
    """

    name: ClassVar[str] = "arm"
    default_noise_std: ClassVar[float] = 10.0
    """One value for every d (chosen by ``experiments/arm_noise_sweep.py``: the
    lowest cost after 1000 updates for 2, 10 and 50 DOFs; 20 converges about twice as fast to a
    15-20 % higher cost)."""
    default_updates: ClassVar[int] = 1000
    """The 50-DOF arm settles after about 500 updates with the default noise."""
    options: ClassVar[tuple[Option, ...]] = (
        Option(
            "dof", int, "joints of the planar arm urdf/planar_arm_{D}.urdf (2, 10 and 50 ship; "
            "default 2)", check=POSITIVE_INT, metavar="D",
        ),
        Option(
            "urdf", str, "the robot, any serial-chain URDF, planar or in 3-D: a path, or the "
            "name of a shipped one (--list-robots)", metavar="PATH|NAME",
        ),
        Option(
            "ee", str, "the end-effector link of the URDF; its movable joints from the root are "
            "the DOFs (default: the link 'ee')", metavar="LINK",
        ),
        Option(
            "via", tuple[float, ...], "via-point G, X,Y,Z in the robot's root frame (X,Y for an "
            "arm in the x-y plane)", parse=Numbers((2, 3)), metavar="X,Y[,Z]",
        ),
        Option(
            "via_time", float, "when to pass through G, seconds", check=POSITIVE,
            metavar="SECONDS",
        ),
        Option(
            "start_joints", tuple[float, ...], "start posture, within the joint limits; "
            "default: zeros clamped into them", parse=Numbers(), metavar="Q1,...,Qd",
        ),
        Option(
            "goal_joints", tuple[float, ...], "goal posture, within the joint limits",
            parse=Numbers(), metavar="Q1,...,Qd",
        ),
        Option(
            "goal_xyz", tuple[float, ...], "end-effector goal, solved by inverse kinematics from "
            "the start posture and 19 random ones within the joint limits, the solution nearest "
            "the start; default: the planar semicircle clamped into the limits",
            parse=Numbers((3,)), metavar="X,Y,Z",
        ),
        Option(
            "limit_weight", float, "weight of the squared excursion outside the URDF's joint "
            "limits per time step (penalised, not clamped; continuous joints have none), 0 off; "
            "default: 1e8 with --urdf, 0 for the paper's arms of --dof",
            check=NON_NEGATIVE, metavar="W",
        ),
    )  # fmt: skip

    @classmethod
    def tuning_dof(cls, options: Mapping[str, object]) -> int | None:
        """``dof``, else the movable joints of ``urdf`` up to ``ee``, else the paper's 2;
        ``None`` where there is no such arm (the task's own error comes when it is built)."""
        if options.get("dof") is not None:
            dof = options["dof"]
            ok = isinstance(dof, int) and dof >= 1 and arm_urdf_path(dof).is_file()
            return dof if ok else None  # type: ignore[return-value]
        if options.get("urdf") is None:
            return DEFAULT_DOF
        try:
            path = find_urdf(options["urdf"])  # type: ignore[arg-type]
            model = load_urdf(path)
            ee = _end_effector_link(path, model, options.get("ee"))  # type: ignore[arg-type]
            return len(_serial_links(model, ee)[1]) or None
        except (OSError, ValueError):
            return None

    def __init__(
        self,
        dof: int | None = None,
        urdf: str | os.PathLike[str] | None = None,
        via: Sequence[float] = (0.5, 0.5),
        via_time: float = 0.3,
        via_weight: float = 1e8,
        acceleration_weight: float = 0.1,
        theta_penalty: float = 0.5,
        ee: str | None = None,
        start_joints: Sequence[float] | None = None,
        goal_joints: Sequence[float] | None = None,
        goal_xyz: Sequence[float] | None = None,
        limit_weight: float | None = None,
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
            path = find_urdf(urdf)
        self.urdf_path = path
        model = load_urdf(path)
        self.end_effector_name = _end_effector_link(path, model, ee)
        self.links, joints = _serial_links(model, self.end_effector_name)
        self.chain = KinematicChain(
            path, [self.end_effector_name], tip=self.end_effector_name, dtype=dtype, device=device
        )
        if joints != list(self.chain.joint_names):  # the tip's path, in URDF order
            raise URDFError(f"{path}: joints {joints} differ from {self.chain.joint_names}")
        d = self.chain.dof
        if dof is not None and dof != d:
            raise ValueError(
                f"dof={dof} but the URDF {path} has {d} movable joints from its root to "
                f"{self.end_effector_name!r}; give one of them or make them agree"
            )
        kw = {"dtype": dtype, "device": self.chain.device}
        lower, upper = self.chain.lower, self.chain.upper
        if start_joints is None:
            start = torch.zeros(d, **kw).clamp(lower, upper)
        else:
            start = self._posture("start_joints", start_joints, kw)
        self.goal_residual: float | None = None
        """IK residual [m] of ``goal_xyz`` (``None`` for a goal in joint space)."""
        if goal_joints is not None and goal_xyz is not None:
            raise ValueError("give goal_joints or goal_xyz (--goal-joints, --goal-xyz), not both")
        if goal_joints is not None:
            goal = self._posture("goal_joints", goal_joints, kw)
        elif goal_xyz is not None:
            goal = self._solve_goal(model, _vector("goal_xyz", goal_xyz, 3, **kw), start)
        else:
            goal = torch.tensor(semicircle_goal(d), **kw).clamp(lower, upper)
        still = goal == start  # eq. 31's amplitude g - y₀ = 0 would leave no forcing term
        amplitude = torch.where(still, 1.0, goal - start) if bool(still.any()) else None
        self.dmp = DMP(
            start, goal, duration, dt, n_basis, amplitude=amplitude, dtype=dtype, device=device
        )
        self.planar = self._is_planar()
        """Whether the end-effector stays in a plane z = const (then G may be ``(x, y)``)."""
        self.via = _vector("via", via, (2, 3), **kw)
        if self.via.numel() == 2 and not self.planar:
            raise ValueError(
                f"via {tuple(via)} has 2 values, but {path}'s end-effector "
                f"{self.end_effector_name!r} does not stay in a plane z = const: give (x, y, z)"
            )
        self.via_time, self.via_weight = float(via_time), float(via_weight)
        self.via_index = self.time_index(via_time)
        self.acceleration_weight = float(acceleration_weight)
        self.theta_penalty = float(theta_penalty)
        if limit_weight is None:
            limit_weight = 0.0 if urdf is None else LIMIT_WEIGHT
        self.limit_weight = float(limit_weight)
        self._limited = self.limit_weight != 0 and bool((lower.isfinite() | upper.isfinite()).any())
        rank = torch.arange(d, 0, -1, **kw)  # d + 1 - i for i = 1..d
        self.dof_weight = rank / rank.sum()
        """``[d]`` w_i = (d + 1 - i) / Σ_j (d + 1 - j): proximal joints cost more (eq. 39)."""
        self.control_weight = theta_weight(theta_penalty, d, dtype, self.dmp.device) * (
            self.dof_weight
        )
        self._via_step = torch.zeros(self.dmp.n_steps, **kw)
        self._via_step[self.via_index] = 1.0

    def _posture(self, name: str, values: Sequence[float], kw: dict) -> Tensor:
        """A joint posture from the user, checked against the chain's length and limits."""
        q = _vector(name, values, self.chain.dof, **kw)
        out = (q < self.chain.lower) | (q > self.chain.upper)
        if bool(out.any()):
            bad = [
                f"{self.chain.joint_names[i]}={q[i].item():g} not in "
                f"[{self.chain.lower[i].item():g}, {self.chain.upper[i].item():g}]"
                for i in out.nonzero()[:, 0].tolist()
            ]
            raise ValueError(f"{name} outside the joint limits: {', '.join(bad)}")
        return q

    def _solve_goal(self, model: yourdfpy.URDF, target: Tensor, start: Tensor) -> Tensor:
        """Joint goal putting the end-effector at ``target [3]`` (IK from ``start``)."""
        q, err = reach_goal(self.chain, target[None], start, restarts=IK_RESTARTS, tol=1e-7)
        self.goal_residual = float(err.max())
        if self.goal_residual > IK_TOLERANCE:
            base, reach = _reach(model, self.links)
            far = math.dist(base, target.tolist())
            raise ValueError(
                f"goal_xyz {tuple(round(v, 6) for v in target.tolist())} is unreachable: no "
                f"IK solve from the start and {IK_RESTARTS - 1} random postures within the "
                f"joint limits got closer than {self.goal_residual:.3g} m; the chain reaches "
                f"at most {reach:.3g} m "
                f"from its first joint at {tuple(round(v, 6) for v in base)}, the goal is "
                f"{far:.3g} m from it"
            )
        return q

    def _is_planar(self) -> bool:
        """Whether the end-effector's z is the same in the start, the goal and two postures in
        between and beyond (joint values mixed by a fixed pattern, clamped into the limits)."""
        y0, g = self.dmp.y0, self.dmp.goal
        mix = torch.sin(torch.arange(1, y0.numel() + 1, dtype=y0.dtype, device=y0.device) * 1.3)
        q = torch.stack([y0, g, y0 + mix * (g - y0 + 1.0), y0 - 0.8 * mix])
        z = self.position(torch.clamp(q, self.chain.lower, self.chain.upper))[:, 2]
        return bool(z.max() - z.min() < 1e-9)

    # ------------------------------------------------------------------ kinematics

    def joint_names(self) -> list[str]:
        return list(self.chain.joint_names)

    def position(self, q: Tensor) -> Tensor:
        """End-effector ``(x, y, z)`` ``[..., 3]`` in the root frame for ``q [..., d]``."""
        return self.chain.positions(q)[..., 0, :]

    def end_effector(self, q: Tensor) -> Tensor:
        """End-effector coordinates compared with G, ``[..., 2]`` (x, y) for a via-point
        ``(x, y)``, else ``[..., 3]``, for joint angles ``q [..., d]`` (FK of the URDF)."""
        return self.chain.positions(q)[..., 0, : self.via.numel()]

    @cached_property
    def link_chain(self) -> KinematicChain:
        """Chain with every link from the root to the end-effector as a frame (for drawing)."""
        return KinematicChain(
            self.urdf_path,
            self.links,
            tip=self.end_effector_name,
            dtype=self.chain.dtype,
            device=self.chain.device,
        )

    def link_positions(self, q: Tensor) -> Tensor:
        """``[..., L, 2]`` origins of the links from the root to the end-effector (the arm's
        polyline, end-effector last) for ``q [..., d]``; ``[..., L, 3]`` if not :attr:`planar`."""
        return self.link_chain.positions(q)[..., : 2 if self.planar else 3]

    def limit_excess(self, position: Tensor) -> Tensor:
        """``[..., d]`` distance of each joint value of ``position [..., d]`` outside its limits
        (0 within them and for continuous joints)."""
        upper, lower = self.chain.upper, self.chain.lower
        return (position - upper).clamp_min(0.0) + (lower - position).clamp_min(0.0)

    # ------------------------------------------------------------------------ cost

    def cost(self, trajectory: Trajectory) -> Tensor:
        acc = trajectory.acceleration.square()  # [..., T, d]
        q = self.acceleration_weight * (acc * self.dof_weight).sum(-1)  # [..., T]
        x = self.end_effector(trajectory.position[..., self.via_index, :])  # [..., 2 or 3]
        miss = (x - self.via).square().sum(-1)
        q = q + self.via_weight * miss[..., None] * self._via_step
        if self._limited:
            q = q + self.limit_weight * self.limit_excess(trajectory.position).square().sum(-1)
        return q

    # --------------------------------------------------------------------- logging

    def describe(self) -> dict[str, float | int | str]:
        via = ", ".join(f"{float(v):g}" for v in self.via)
        extra: dict[str, float | int | str] = {"ee": self.end_effector_name}
        if self.goal_residual is not None:
            extra["goal_ik_residual"] = self.goal_residual
        return {
            **super().describe(),
            "urdf": str(self.urdf_path),
            "via": f"({via})",
            "via_time": self.via_time,
            **extra,
            "limit_weight": self.limit_weight,
        }

    def figure(self, trajectories: Mapping[str, Trajectory], into: Figure | None = None) -> Figure:
        """End-effector paths of the roll-outs (``[T, d]`` each) with G, and a stroboscopic
        sketch of the arm along the last one (as Figure 3b,d,f); for an arm that is not
        :attr:`planar`, in three orthogonal projections with the goal too. Always a new figure
        (``into`` is ignored)."""
        del into
        from torchpi2.plots import arm_paths, arm_paths_3d

        start = self.dmp.y0[None]
        with torch.no_grad():
            arms = {
                label: self.link_positions(torch.cat([start, r.position.detach()]))
                for label, r in trajectories.items()
            }
        paths = {label: a[:, -1] for label, a in arms.items()}
        arm = next(reversed(arms.values())) if arms else None
        via = tuple(float(v) for v in self.via)
        if self.planar:
            return arm_paths(paths, via=via, arm=arm, title=f"{self.dmp.dof}-DOF arm")
        with torch.no_grad():
            excess = max(
                (float(self.limit_excess(r.position).max()) for r in trajectories.values()),
                default=0.0,
            )
            goal = tuple(self.position(self.dmp.goal).tolist())
        title = f"{self.dmp.dof}-DOF arm, end-effector {self.end_effector_name!r}"
        if excess > 0:
            title += f", up to {excess:.3g} outside the joint limits"
        return arm_paths_3d(paths, via=via, goal=goal, arm=arm, title=title)
