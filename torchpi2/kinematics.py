"""Batched, differentiable forward and inverse kinematics of URDF robots.

Built on pytorch-kinematics (forward kinematics) and yourdfpy (URDF loading and checks); see
``shared/LIBRARIES.md`` for the measured behaviour of both. The main pieces:

* :func:`load_urdf` loads a URDF with yourdfpy and turns every problem that would otherwise give
  silently wrong kinematics (a namespaced ``<robot>``, a movable joint without ``<axis>``, ...)
  into a :class:`URDFError` that names the file.
* :class:`KinematicChain` gives the positions of chosen links for joint configurations of any
  batch shape ``[..., dof]``, differentiably, plus their analytic Jacobian.
* :func:`inverse_kinematics` is a batched damped-least-squares (Levenberg–Marquardt) solver for
  position targets of one or several links, respecting joint limits.
* :func:`planar_positions` is the closed form of the planar arms of
  :func:`torchpi2.robots.planar_arm_urdf`, a fast reference.

Shapes use ``...`` for any number of leading batch dimensions, ``dof`` for the number of actuated
joints of the chain and ``F`` for the number of requested frames.
"""

from __future__ import annotations

import copy
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Literal, overload

import pytorch_kinematics as pk
import torch
import yourdfpy
from torch import Tensor

__all__ = [
    "SUPPORTED_JOINT_TYPES",
    "KinematicChain",
    "URDFError",
    "inverse_kinematics",
    "load_urdf",
    "planar_positions",
    "position_error",
]

SUPPORTED_JOINT_TYPES: tuple[str, ...] = ("revolute", "continuous", "prismatic", "fixed")
"""Joint types pytorch-kinematics handles (it rejects ``floating`` and ``planar``)."""

_MOVABLE_JOINT_TYPES = ("revolute", "continuous", "prismatic")


class URDFError(ValueError):
    """A URDF file that cannot be used; the message names the file and what is wrong with it."""


def _fail(path: Path | str, what: str) -> URDFError:
    return URDFError(f"{path}: {what}")


def _names(names: Sequence[str], limit: int = 12) -> str:
    """``'a', 'b', ... (+n more)`` for error messages."""
    shown = ", ".join(repr(n) for n in names[:limit])
    return shown + (f", ... (+{len(names) - limit} more)" if len(names) > limit else "")


def _check_xml(path: Path, data: bytes) -> None:
    """The checks that need the raw XML (yourdfpy's parser hides these problems)."""
    try:
        root = ET.fromstring(data)
    except ET.ParseError as err:
        raise _fail(path, f"not a well-formed XML document ({err})") from None
    if root.tag.startswith("{"):
        namespace = root.tag[1:].partition("}")[0]
        raise _fail(
            path,
            f"<robot> has the default XML namespace xmlns={namespace!r}; yourdfpy would load it "
            "with zero joints (while validate() passes). Remove the xmlns attribute.",
        )
    if root.tag != "robot":
        raise _fail(path, f"the root element is <{root.tag}>, expected <robot>")
    unnamed = [
        f"<{el.tag}> #{i + 1}"
        for tag in ("link", "joint")
        for i, el in enumerate(root.findall(tag))
        if not el.get("name")
    ]
    if unnamed:
        raise _fail(path, f"element(s) without a name attribute: {', '.join(unnamed)}")
    no_axis = [
        joint.get("name", "?")
        for joint in root.findall("joint")
        if joint.get("type") in _MOVABLE_JOINT_TYPES and joint.find("axis") is None
    ]
    if no_axis:
        raise _fail(
            path,
            f"movable joint(s) {_names(no_axis)} have no <axis>: the URDF spec (and yourdfpy) "
            "default to x, pytorch-kinematics to z, so write <axis xyz=...> explicitly",
        )


def _check_limits(path: Path, urdf: yourdfpy.URDF) -> None:
    """``<limit>`` as pytorch-kinematics and yourdfpy need it, naming the joint (validate() does
    not say which joint is wrong)."""
    problems = []
    for j in urdf.robot.joints:
        if j.type in ("revolute", "prismatic") and j.limit is None:
            problems.append(f"{j.name!r} ({j.type}) has no <limit>")
            continue
        if j.limit is None:
            continue
        needed = ["effort", "velocity"]
        if j.type in ("revolute", "prismatic"):
            needed += ["lower", "upper"]
        missing = [a for a in needed if getattr(j.limit, a) is None]
        if missing:
            problems.append(f"the <limit> of {j.name!r} misses {', '.join(missing)}")
        elif j.type in ("revolute", "prismatic") and j.limit.lower > j.limit.upper:
            problems.append(f"{j.name!r} has lower limit {j.limit.lower} > upper {j.limit.upper}")
    if problems:
        raise _fail(path, "; ".join(problems))


def _check_tree(path: Path, urdf: yourdfpy.URDF) -> None:
    """Joints refer to existing links and form one tree."""
    links = set(urdf.link_map)
    broken = [
        f"{j.name!r} ({'parent' if j.parent not in links else 'child'} "
        f"{j.parent if j.parent not in links else j.child!r})"
        for j in urdf.robot.joints
        if j.parent not in links or j.child not in links
    ]
    if broken:
        raise _fail(path, f"joint(s) refer to links that do not exist: {', '.join(broken)}")
    children = [j.child for j in urdf.robot.joints]
    twice = sorted({c for c in children if children.count(c) > 1})
    if twice:
        raise _fail(path, f"link(s) {_names(twice)} are the child of more than one joint")
    roots = [name for name in urdf.link_map if name not in set(children)]
    if len(roots) != 1:
        raise _fail(
            path,
            f"the links must form one tree with a single root, found {len(roots)} roots"
            + (f": {_names(roots)}" if roots else " (a cycle)"),
        )


def _root_link(urdf: yourdfpy.URDF) -> str:
    """The link that is no joint's child (unique after :func:`_check_tree`)."""
    children = {j.child for j in urdf.robot.joints}
    return next(name for name in urdf.link_map if name not in children)


def load_urdf(path: str | os.PathLike[str], *, build_scene_graph: bool = False) -> yourdfpy.URDF:
    """Load a URDF with yourdfpy, checking it can be used for kinematics here.

    Meshes are never loaded.

    Args:
        path: the ``.urdf`` file.
        build_scene_graph: build yourdfpy's trimesh scene (for its own FK or rendering).

    Returns:
        The yourdfpy model.

    Raises:
        URDFError: naming the file, if it does not exist, is not well-formed XML, its ``<robot>``
            has a default XML namespace (yourdfpy's zero-joint pitfall), a link or joint has no
            name, a movable joint has no ``<axis>``, it has no joints, a joint type is not in
            :data:`SUPPORTED_JOINT_TYPES`, a ``<limit>`` lacks ``effort``/``velocity`` (or a
            revolute/prismatic joint lacks ``lower``/``upper``), yourdfpy's ``validate()`` fails
            (its errors are included), or the joints do not connect existing links into one tree.
    """
    p = Path(path)
    if not p.exists():
        raise _fail(p, "file not found")
    if not p.is_file():
        raise _fail(p, "not a regular file")
    _check_xml(p, p.read_bytes())
    try:
        urdf = yourdfpy.URDF.load(
            str(p), build_scene_graph=False, build_collision_scene_graph=False, load_meshes=False
        )
    except Exception as err:  # yourdfpy raises KeyError/AttributeError on missing pieces
        raise _fail(p, f"yourdfpy cannot parse it: {type(err).__name__}: {err}") from err
    joints = urdf.robot.joints
    if not joints:
        raise _fail(p, "the URDF has no <joint>")
    unsupported = [f"{j.name!r} ({j.type})" for j in joints if j.type not in SUPPORTED_JOINT_TYPES]
    if unsupported:
        raise _fail(
            p,
            f"unsupported joint type(s): {', '.join(unsupported)}; supported are "
            f"{', '.join(SUPPORTED_JOINT_TYPES)}",
        )
    _check_limits(p, urdf)
    try:
        valid = urdf.validate()
    except Exception as err:  # validate() itself trips over some incomplete models
        raise _fail(p, f"yourdfpy validate() crashed: {type(err).__name__}: {err}") from err
    if not valid:
        raise _fail(p, "yourdfpy validate() failed: " + "; ".join(str(e) for e in urdf.errors))
    _check_tree(p, urdf)
    if build_scene_graph:
        urdf = yourdfpy.URDF(robot=urdf.robot, build_scene_graph=True, load_meshes=False)
    return urdf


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

        try:
            full = pk.build_chain_from_urdf(self.path.read_bytes())
        except Exception as err:
            raise _fail(
                self.path, f"pytorch-kinematics cannot build a chain: {type(err).__name__}: {err}"
            ) from err
        urdf_root = _root_link(self.urdf)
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


def position_error(chain: KinematicChain, q: Tensor, targets: Tensor) -> Tensor:
    """Distance of each requested frame from its target.

    Args:
        chain: the kinematic chain.
        q: joint values ``[..., dof]``.
        targets: target positions ``[..., F, 3]`` (broadcast against ``q``'s batch shape).

    Returns:
        ``[..., F]``, the Euclidean norm of ``positions(q) - targets``.
    """
    return torch.linalg.vector_norm(chain.positions(q) - targets, dim=-1)


@overload
def inverse_kinematics(
    chain: KinematicChain,
    targets: Tensor,
    q0: Tensor,
    iterations: int = ...,
    tol: float = ...,
    damping: float = ...,
    return_error: Literal[False] = ...,
    max_step: float | None = ...,
) -> Tensor: ...


@overload
def inverse_kinematics(
    chain: KinematicChain,
    targets: Tensor,
    q0: Tensor,
    iterations: int = ...,
    tol: float = ...,
    damping: float = ...,
    *,
    return_error: Literal[True],
    max_step: float | None = ...,
) -> tuple[Tensor, Tensor]: ...


def inverse_kinematics(
    chain: KinematicChain,
    targets: Tensor,
    q0: Tensor,
    iterations: int = 100,
    tol: float = 1e-6,
    damping: float = 1e-3,
    return_error: bool = False,
    max_step: float | None = 0.5,
) -> Tensor | tuple[Tensor, Tensor]:
    """Joint values that put the requested frames at target positions (batched LM / DLS).

    Each iteration takes the damped-least-squares step ``Δq = Jᵀ (J Jᵀ + λ I)⁻¹ e`` (or the
    equivalent ``(Jᵀ J + λ I)⁻¹ Jᵀ e`` when ``3F > dof``) for the stacked residual ``e`` of all
    frames, clamps ``q + Δq`` into the joint limits and keeps it only if it lowers the squared
    residual (Levenberg–Marquardt): then ``λ`` halves (down to ``1e-6·damping``), otherwise it
    grows tenfold. Every batch element has its own ``λ`` and stops once all its frames are
    within ``tol``. Runs without autograd; the result carries no gradient.

    It is a local method: it finds the solution near ``q0``. A joint that lands exactly on a limit
    where the chain is singular (a straight knee whose limit is 0) is a stationary point it cannot
    leave, so start from a configuration away from such poses (e.g. bent knees); check the
    returned error.

    Args:
        chain: the kinematic chain (e.g. a 12-DOF quadruped with its four feet as frames).
        targets: target positions ``[..., F, 3]`` in the root frame.
        q0: initial joint values ``[..., dof]``; clamped into the limits first. The batch shapes
            of ``targets`` and ``q0`` are broadcast.
        iterations: maximum number of iterations.
        tol: convergence threshold on each frame's distance to its target (metres).
        damping: initial damping ``λ`` (added to the diagonal, units of length²).
        return_error: also return the remaining per-frame distance.
        max_step: largest Euclidean norm of one step ``Δq`` (radians/metres); longer steps are
            shortened. Without it, steps near a singular configuration (e.g. a stretched arm) are
            huge and often end in a joint limit. ``None`` disables it.

    Returns:
        ``q [..., dof]`` or, with ``return_error``, ``(q, error [..., F])``.

    Raises:
        ValueError: on shapes that do not match the chain.
    """
    F, dof = chain.n_frames, chain.dof
    if targets.ndim < 2 or tuple(targets.shape[-2:]) != (F, 3):
        raise ValueError(f"targets must have shape [..., {F}, 3], got {list(targets.shape)}")
    chain._check_q(q0)
    if targets.dtype != chain.dtype:
        raise TypeError(f"targets have dtype {targets.dtype}, the chain {chain.dtype}")
    if iterations < 0 or not tol >= 0 or not damping > 0:
        raise ValueError("need iterations >= 0, tol >= 0 and damping > 0")
    batch = torch.broadcast_shapes(targets.shape[:-2], q0.shape[:-1])
    m = 3 * F
    target = targets.detach().expand(*batch, F, 3).reshape(-1, m)
    q = chain.clamp(q0.detach().expand(*batch, dof)).reshape(-1, dof).clone()
    n = q.shape[0]
    eye = torch.eye(min(m, dof), dtype=q.dtype, device=q.device)
    lam_min = 1e-6 * damping

    def evaluate(q_: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        p_, jac_ = chain.jacobian(q_)
        e_ = target - p_.reshape(n, m)
        return e_, jac_.reshape(n, m, dof), e_.view(n, F, 3).norm(dim=-1)

    with torch.no_grad():
        e, jac, err = evaluate(q)
        lam = torch.full((n,), float(damping), dtype=q.dtype, device=q.device)
        for _ in range(iterations):
            active = (err > tol).any(dim=-1)
            if not bool(active.any()):
                break
            reg = lam.view(n, 1, 1) * eye
            step = _dls_step(jac, e, reg, m <= dof)
            # Active set: a joint at a limit that the step pushes outwards is frozen and the step
            # re-solved without it, so that the other joints take over.
            blocked = ((q >= chain.upper) & (step > 0)) | ((q <= chain.lower) & (step < 0))
            if bool(blocked.any()):
                free = (~blocked).to(q.dtype).unsqueeze(-2)  # [n, 1, dof]
                step = _dls_step(jac * free, e, reg, m <= dof) * free.squeeze(-2)
            if max_step is not None:  # trust region: no leap across the workspace
                norm = torch.linalg.vector_norm(step, dim=-1, keepdim=True)
                step = step * (max_step / norm.clamp_min(max_step))
            q_new = torch.clamp(q + step, chain.lower, chain.upper)
            e_new, jac_new, err_new = evaluate(q_new)
            accept = active & (e_new.square().sum(-1) < e.square().sum(-1))
            q = torch.where(accept.unsqueeze(-1), q_new, q)
            e = torch.where(accept.unsqueeze(-1), e_new, e)
            jac = torch.where(accept.view(n, 1, 1), jac_new, jac)
            err = torch.where(accept.unsqueeze(-1), err_new, err)
            lam_next = torch.where(
                accept, (lam * 0.5).clamp_min(lam_min), (lam * 10.0).clamp_max(1e12)
            )
            lam = torch.where(active, lam_next, lam)
    q_out = q.reshape(*batch, dof)
    if return_error:
        return q_out, err.reshape(*batch, F)
    return q_out


def _dls_step(jac: Tensor, e: Tensor, reg: Tensor, wide: bool) -> Tensor:
    """Damped least-squares step ``[n, dof]`` for ``jac [n, m, dof]``, ``e [n, m]``.

    ``reg`` is ``λ I`` of size ``min(m, dof)``; ``wide`` (``m <= dof``) picks the smaller system.
    """
    jt = jac.transpose(-1, -2)  # [n, dof, m]
    if wide:
        return (jt @ torch.linalg.solve(jac @ jt + reg, e.unsqueeze(-1))).squeeze(-1)
    return torch.linalg.solve(jt @ jac + reg, (jt @ e.unsqueeze(-1))).squeeze(-1)


def planar_positions(q: Tensor, total_length: float = 1.0) -> Tensor:
    """Closed-form end-effector position of :func:`torchpi2.robots.planar_arm_urdf`'s arm.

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
