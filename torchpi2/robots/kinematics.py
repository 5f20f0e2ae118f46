"""Batched, differentiable forward kinematics of URDF robots on pytorch-kinematics.

* :class:`KinematicChain` gives the positions of chosen links for joint configurations of any
  batch shape ``[..., dof]``, differentiably, plus their analytic Jacobian.
* :func:`quat_rotate` and :func:`quat_to_rpy` turn base orientations (unit quaternions) into
  rotations and roll-pitch-yaw angles. pytorch-kinematics' ``transforms.quaternion_apply`` and
  ``matrix_to_euler_angles`` compute the same to 1e-15, but not bit for bit, and the dog's contact
  dynamics amplify that: one run's cost after 100 trials moved by 0.2 %. These keep the dog's
  reproduction identical.
* :func:`planar_positions` is the closed form of the planar arms of
  :func:`torchpi2.robots.planar_arm.planar_arm_urdf`, a fast reference.

Shapes use ``...`` for any number of leading batch dimensions, ``dof`` for the number of actuated
joints of the chain and ``F`` for the number of requested frames. Loading and checking the URDF
is :mod:`torchpi2.robots.urdf`; inverse kinematics is :mod:`torchpi2.robots.ik`.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import torch
from torch import Tensor

from torchpi2.robots.urdf import _fail, _names, load_urdf, root_link

if TYPE_CHECKING:
    import pytorch_kinematics as pk

__all__ = ["KinematicChain", "planar_positions", "quat_rotate", "quat_to_rpy"]


@contextmanager
def _quiet_parser() -> Iterator[None]:
    """pytorch-kinematics' URDF parser without its stderr lines on the tags it does not read
    (``Unknown tag "inertial"`` for valid URDFs); yourdfpy has validated the file already."""
    from pytorch_kinematics.urdf_parser_py.xml_reflection import core

    previous = core.on_error
    core.on_error = lambda message: None
    try:
        yield
    finally:
        core.on_error = previous


def _branch_to(frame: pk.frame.Frame, tip: str) -> pk.frame.Frame | None:
    """Copy of the frame tree below ``frame`` with only the path to ``tip`` (``None`` if ``tip``
    is not below ``frame``); frames are shallow copies, their links and joints shared."""
    if frame.name == tip:
        children = []
    else:
        below = (_branch_to(child, tip) for child in frame.children)
        children = [b for b in below if b is not None][:1]
        if not children:
            return None
    kept = copy.copy(frame)
    kept.children = children
    return kept


class KinematicChain:
    """Positions of chosen links of a URDF robot, batched and differentiable.

    The joint order of every ``q`` is :attr:`joint_names` (pytorch-kinematics' depth-first order
    of the actuated joints; for the planar arms ``joint_1..joint_d``). Positions are expressed in
    the frame of the root link.

    Args:
        urdf_path: the URDF file (checked with :func:`load_urdf`).
        frames: names of the links whose origins :meth:`positions` returns, in this order
            (e.g. ``["ee"]`` or four feet and ``"nose"``).
        root: link to use as the root: only the joints below it are actuated and positions are
            expressed in its frame. Default: the root link of the URDF.
        tip: keep only the links from the root to this link (a serial chain): branches off that
            path (fingers, sensors) and the links below ``tip`` are dropped, so their joints are
            not actuated (they do not move ``tip``). Every requested frame must be on the path.
        dtype: floating dtype of the chain; every ``q`` must have it.
        device: device of the chain; every ``q`` must be on it.

    Raises:
        URDFError: if the URDF is not usable (see :func:`load_urdf`), a requested frame or the
            root is not a link of it (the message names them), a requested frame or ``tip`` is
            not below ``root``, a requested frame is not on the path to ``tip``, or it has mimic
            joints (pytorch-kinematics treats them as independent).
        ValueError: if ``frames`` is empty.
    """

    def __init__(
        self,
        urdf_path: str | os.PathLike[str],
        frames: Sequence[str],
        root: str | None = None,
        *,
        tip: str | None = None,
        dtype: torch.dtype = torch.float64,
        device: str | torch.device = "cpu",
    ) -> None:
        if isinstance(frames, str):
            frames = [frames]
        frames = list(frames)
        if not frames:
            raise ValueError("KinematicChain: at least one frame (link name) is required")
        self.path = Path(urdf_path)
        self.urdf = load_urdf(self.path)
        links = list(self.urdf.link_map)
        missing = [f for f in frames if f not in self.urdf.link_map]
        if missing:
            raise _fail(
                self.path,
                f"requested frame(s) {_names(missing)} are not links of the URDF "
                f"(its links: {_names(links)})",
            )
        if root is not None and root not in self.urdf.link_map:
            raise _fail(
                self.path,
                f"root link {root!r} is not a link of the URDF (its links: {_names(links)})",
            )
        mimic = [j.name for j in self.urdf.robot.joints if j.mimic is not None]
        if mimic:
            raise _fail(self.path, f"mimic joints are not supported: {_names(mimic)}")

        import pytorch_kinematics as pk  # here: its import costs most of a second

        try:
            with _quiet_parser():
                full = pk.build_chain_from_urdf(self.path.read_bytes())
        except Exception as err:
            raise _fail(
                self.path, f"pytorch-kinematics cannot build a chain: {type(err).__name__}: {err}"
            ) from err
        urdf_root = root_link(self.urdf)
        if root is not None and root != urdf_root:
            sub_root = copy.deepcopy(full.find_frame(root))
            sub_root.joint = pk.frame.Joint()  # the new root does not move
            chain = pk.Chain(sub_root)
        else:
            chain = full
        not_below = [f for f in frames if f not in chain.frame_to_idx]
        if not_below:
            raise _fail(
                self.path, f"requested frame(s) {_names(not_below)} are not below root {root!r}"
            )
        if tip is not None:
            if tip not in chain.frame_to_idx:
                raise _fail(self.path, f"tip {tip!r} is not below root {root or urdf_root!r}")
            chain = pk.Chain(_branch_to(chain._root, tip))
            off_path = [f for f in frames if f not in chain.frame_to_idx]
            if off_path:
                raise _fail(
                    self.path,
                    f"requested frame(s) {_names(off_path)} are not on the path to tip {tip!r}",
                )
        self.chain: pk.Chain = chain.to(dtype=dtype, device=device)
        self.frames: tuple[str, ...] = tuple(frames)
        self.root: str = root if root is not None else urdf_root
        self.dtype = dtype
        self.device = torch.device(device)
        self._build_tables()

    def _build_tables(self) -> None:
        """Index tables for FK and the analytic Jacobian."""
        chain = self.chain
        self._joint_names = tuple(chain.get_joint_parameter_names())
        dof = len(self._joint_names)
        joint_col = {name: i for i, name in enumerate(self._joint_names)}

        # Walk the frame tree: the frame each joint drives, its axis and type, and for every
        # frame the actuated joints above it.
        joint_frame: list[str] = [""] * dof
        axes = torch.zeros(dof, 3, dtype=self.dtype, device=self.device)
        prismatic = torch.zeros(dof, dtype=torch.bool, device=self.device)
        ancestors: dict[str, list[int]] = {}
        stack: list[tuple[pk.frame.Frame, list[int]]] = [(chain.find_frame(self.root), [])]
        while stack:
            frame, above = stack.pop()
            joint = frame.joint
            if joint.joint_type != "fixed" and joint.name in joint_col:
                j = joint_col[joint.name]
                joint_frame[j] = frame.name
                axes[j] = joint.axis.to(dtype=self.dtype, device=self.device)
                prismatic[j] = joint.joint_type == "prismatic"
                above = [*above, j]
            ancestors[frame.name] = above
            stack.extend((child, above) for child in frame.children)

        # positions() asks FK for the requested frames, jacobian() also for the joint frames;
        # each distinct frame once.
        self._pos_names = list(dict.fromkeys(self.frames))
        self._jac_names = list(dict.fromkeys([*self.frames, *joint_frame]))
        self._pos_cols = self._index(self._pos_names, self.frames)
        self._jac_frame_cols = self._index(self._jac_names, self.frames)
        self._jac_joint_cols = self._index(self._jac_names, joint_frame)
        self._axes = axes
        self._prismatic = prismatic
        mask = torch.zeros(len(self.frames), dof, dtype=self.dtype, device=self.device)
        for f, name in enumerate(self.frames):
            mask[f, ancestors[name]] = 1.0
        self._ancestor_mask = mask  # [F, dof]: 1 where joint moves frame

        # Limits from yourdfpy: pytorch-kinematics reads a continuous joint's <limit> without
        # lower/upper as [0, 0].
        lower, upper = [], []
        for name in self._joint_names:
            joint = self.urdf.joint_map[name]
            if joint.type == "continuous" or joint.limit is None:
                lower.append(-math.inf)
                upper.append(math.inf)
            else:
                lower.append(joint.limit.lower if joint.limit.lower is not None else -math.inf)
                upper.append(joint.limit.upper if joint.limit.upper is not None else math.inf)
        self._lower = torch.tensor(lower, dtype=self.dtype, device=self.device)
        self._upper = torch.tensor(upper, dtype=self.dtype, device=self.device)

    def _index(self, names: list[str], wanted: Sequence[str]) -> Tensor:
        return torch.tensor([names.index(n) for n in wanted], dtype=torch.long, device=self.device)

    # ------------------------------------------------------------------ properties

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Actuated joints in the order of the last dimension of every ``q``."""
        return self._joint_names

    @property
    def dof(self) -> int:
        """Number of actuated joints."""
        return len(self._joint_names)

    @property
    def n_frames(self) -> int:
        """Number of requested frames ``F``."""
        return len(self.frames)

    @property
    def lower(self) -> Tensor:
        """Lower joint limits, ``[dof]`` (``-inf`` for continuous joints)."""
        return self._lower

    @property
    def upper(self) -> Tensor:
        """Upper joint limits, ``[dof]`` (``+inf`` for continuous joints)."""
        return self._upper

    def __repr__(self) -> str:
        return (
            f"KinematicChain({str(self.path)!r}, frames={list(self.frames)}, root={self.root!r}, "
            f"dof={self.dof}, dtype={self.dtype}, device={self.device})"
        )

    # ------------------------------------------------------------------ kinematics

    def _check_q(self, q: Tensor) -> None:
        if not isinstance(q, Tensor):
            raise TypeError(f"q must be a torch.Tensor, got {type(q).__name__}")
        if q.ndim == 0 or q.shape[-1] != self.dof:
            raise ValueError(
                f"q must have shape [..., {self.dof}] (the chain's dof), got {list(q.shape)}"
            )
        if q.dtype != self.dtype:
            raise TypeError(f"q has dtype {q.dtype}, the chain {self.dtype}; convert one of them")

    def clamp(self, q: Tensor) -> Tensor:
        """``q [..., dof]`` clamped into ``[lower, upper]``."""
        self._check_q(q)
        return torch.clamp(q, self._lower, self._upper)

    def _fk(self, q_flat: Tensor, names: list[str]) -> Tensor:
        """Transforms of the frames ``names`` in the root frame, ``[N, K, 4, 4]``.

        ``q_flat`` is ``[N, dof]``: pytorch-kinematics takes only two-dimensional inputs.
        """
        indices = self.chain.get_frame_indices(*names)
        transforms = self.chain.forward_kinematics(q_flat, frame_indices=indices)
        return torch.stack([transforms[n].get_matrix() for n in names], dim=1)

    def positions(self, q: Tensor) -> Tensor:
        """Positions of the requested frames in the root frame.

        Differentiable with respect to ``q`` through pytorch-kinematics' analytic backward
        (first derivatives only: a double backward, e.g. ``create_graph=True``, is not exact).

        Args:
            q: joint values ``[..., dof]`` in the order of :attr:`joint_names`.

        Returns:
            ``[..., F, 3]``, the origin of each frame of :attr:`frames`.

        Raises:
            ValueError: if the last dimension of ``q`` is not :attr:`dof`.
            TypeError: if ``q`` is not a tensor of the chain's dtype.
        """
        self._check_q(q)
        batch = q.shape[:-1]
        flat = q.reshape(-1, self.dof)
        if flat.shape[0] == 0:
            return q.new_zeros(*batch, self.n_frames, 3)
        frame_mats = self._fk(flat, self._pos_names)[:, self._pos_cols]
        return frame_mats[..., :3, 3].reshape(*batch, self.n_frames, 3)

    def jacobian(self, q: Tensor) -> tuple[Tensor, Tensor]:
        """Positions and their analytic Jacobian with respect to ``q``.

        Column ``j`` for frame ``f`` is ``z_j × (p_f - o_j)`` for a revolute joint ``j`` above
        ``f`` (axis ``z_j`` through ``o_j``), ``z_j`` for a prismatic one, and zero otherwise.
        Not differentiable (computed from detached transforms).

        Args:
            q: joint values ``[..., dof]``.

        Returns:
            ``(positions [..., F, 3], jacobian [..., F, 3, dof])``.
        """
        self._check_q(q)
        batch = q.shape[:-1]
        flat = q.detach().reshape(-1, self.dof)
        F, dof = self.n_frames, self.dof
        if flat.shape[0] == 0:
            return q.new_zeros(*batch, F, 3), q.new_zeros(*batch, F, 3, dof)
        with torch.no_grad():
            mats = self._fk(flat, self._jac_names)  # [N, K, 4, 4]
            p = mats[:, self._jac_frame_cols, :3, 3]  # [N, F, 3]
            joint_mats = mats[:, self._jac_joint_cols]  # [N, dof, 4, 4]
            z = (joint_mats[..., :3, :3] @ self._axes.unsqueeze(-1)).squeeze(-1)  # [N, dof, 3]
            o = joint_mats[..., :3, 3]  # [N, dof, 3]
            lever = p.unsqueeze(2) - o.unsqueeze(1)  # [N, F, dof, 3]
            z_b = z.unsqueeze(1).expand_as(lever)
            cols = torch.where(
                self._prismatic.view(1, 1, dof, 1), z_b, torch.linalg.cross(z_b, lever, dim=-1)
            )
            cols = cols * self._ancestor_mask.view(1, F, dof, 1)
            jac = cols.transpose(-1, -2)  # [N, F, 3, dof]
        return p.reshape(*batch, F, 3), jac.reshape(*batch, F, 3, dof)


def planar_positions(q: Tensor, total_length: float = 1.0) -> Tensor:
    """Closed-form end-effector position of the planar arms of
    :func:`torchpi2.robots.planar_arm.planar_arm_urdf`.

    ``x = (L/d) Σ_i cos(Σ_{j≤i} q_j)``, ``y = (L/d) Σ_i sin(Σ_{j≤i} q_j)``.

    Args:
        q: joint angles ``[..., d]``, ``d >= 1``.
        total_length: length ``L`` of the stretched-out arm.

    Returns:
        ``[..., 2]``, the end-effector ``(x, y)``. Differentiable.
    """
    if q.ndim == 0 or q.shape[-1] < 1:
        raise ValueError(f"q must have shape [..., d] with d >= 1, got {list(q.shape)}")
    angles = torch.cumsum(q, dim=-1)
    scale = total_length / q.shape[-1]
    return scale * torch.stack((torch.cos(angles).sum(-1), torch.sin(angles).sum(-1)), dim=-1)


def quat_to_rpy(quat: Tensor) -> Tensor:
    """Roll, pitch, yaw [rad] (intrinsic z-y'-x'') of unit quaternions ``(w, x, y, z)``.

    ``[..., 4] -> [..., 3]``.
    """
    w, x, y, z = quat.unbind(-1)
    roll = torch.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = torch.asin(torch.clamp(2 * (w * y - z * x), -1.0, 1.0))
    yaw = torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return torch.stack((roll, pitch, yaw), dim=-1)


def quat_rotate(quat: Tensor, v: Tensor) -> Tensor:
    """Rotate vectors ``v [..., 3]`` by unit quaternions ``quat [..., 4]`` ``(w, x, y, z)``."""
    w = quat[..., :1]
    u = quat[..., 1:]
    t = 2 * torch.linalg.cross(u, v.expand_as(u), dim=-1)
    return v + w * t + torch.linalg.cross(u, t, dim=-1)
