"""URDF files: where they are, and loading them safely with yourdfpy.

* :func:`urdf_file` is the one place that locates the robots shipped with torchpi2 (the
  repository's top-level ``urdf/`` folder, which a wheel installs as ``torchpi2/urdf/``);
  :func:`find_urdf` takes a path or the name of a shipped robot (``--urdf spatial_arm_6``), and
  :func:`shipped_urdfs` lists them.
* :func:`load_urdf` loads a URDF with yourdfpy and turns every problem that would otherwise give
  silently wrong kinematics (a namespaced ``<robot>``, a movable joint without ``<axis>``, ...)
  into a :class:`URDFError` that names the file. The XML is parsed with the standard library's
  parser, which resolves no external entities; meshes are never loaded.

pytorch-kinematics parses joint origins in float32, so FK of a chain built from a URDF agrees
with a closed form to about 1e-8 m in float64, not to round-off.
"""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import yourdfpy

__all__ = [
    "SUPPORTED_JOINT_TYPES",
    "URDFError",
    "find_urdf",
    "load_urdf",
    "root_link",
    "shipped_urdfs",
    "urdf_dir",
    "urdf_file",
]

_PACKAGE = Path(__file__).resolve().parents[1]


def urdf_dir() -> Path:
    """The folder of the URDFs shipped with torchpi2.

    ``torchpi2/urdf/`` in an installed wheel, else the repository's ``urdf/`` beside the
    ``torchpi2/`` package (a checkout or an editable install).
    """
    for candidate in (_PACKAGE / "urdf", _PACKAGE.parent / "urdf"):
        if candidate.is_dir():
            return candidate
    return _PACKAGE.parent / "urdf"


def urdf_file(name: str) -> Path:
    """Path of the shipped URDF ``name`` (e.g. ``"planar_arm_10.urdf"``); it may not exist."""
    return urdf_dir() / name


def shipped_urdfs() -> list[str]:
    """File names of the URDFs shipped with torchpi2, sorted."""
    return sorted(p.name for p in urdf_dir().glob("*.urdf"))


def find_urdf(name: str | os.PathLike[str]) -> Path:
    """The URDF ``name``: a file that exists, else the shipped robot of that name, with or without
    ``.urdf`` (``spatial_arm_6``, ``spatial_arm_6.urdf``, ``urdf/spatial_arm_6.urdf``), from any
    working directory and from an installed wheel. Any other path is returned as it is (so that
    :func:`load_urdf` names it when it does not exist).

    Raises:
        URDFError: a bare name that is neither a file nor a shipped robot; the message lists them.
    """
    p = Path(name)
    if p.exists() or p.parent not in (Path("."), Path("urdf")):  # a path elsewhere stays a path
        return p
    for candidate in (p.name, p.name + ".urdf"):
        shipped = urdf_file(candidate)
        if candidate.endswith(".urdf") and shipped.is_file():
            return shipped
    raise _fail(
        p,
        f"file not found, and torchpi2 ships no robot of that name; shipped: "
        f"{', '.join(shipped_urdfs())} (python -m torchpi2 --list-robots)",
    )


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


def _check_numbers(path: Path, urdf: yourdfpy.URDF) -> None:
    """Every joint's limits and origin finite, every movable joint's axis finite and not zero
    (a NaN limit or a zero axis would fail later, deep in the solvers, without the joint's
    name)."""
    problems = []
    for j in urdf.robot.joints:
        if j.limit is not None:
            values = {a: getattr(j.limit, a) for a in ("lower", "upper", "effort", "velocity")}
            bad = [f"{a}={v}" for a, v in values.items() if v is not None and not np.isfinite(v)]
            if bad:
                problems.append(f"the <limit> of {j.name!r} is not finite ({', '.join(bad)})")
        if j.origin is not None and not np.isfinite(np.asarray(j.origin, dtype=float)).all():
            problems.append(f"the <origin> of {j.name!r} is not finite")
        if j.type != "fixed" and j.axis is not None:
            axis = np.asarray(j.axis, dtype=float)
            if not np.isfinite(axis).all() or not np.linalg.norm(axis) > 0:
                problems.append(f"the <axis> of {j.name!r} is {axis.tolist()}, not a direction")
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


def root_link(urdf: yourdfpy.URDF) -> str:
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
    import yourdfpy  # here, not at the top: trimesh's half second only where a URDF is read

    try:
        with warnings.catch_warnings():  # trimesh on a NaN origin: named by _check_numbers
            warnings.simplefilter("ignore", RuntimeWarning)
            urdf = yourdfpy.URDF.load(
                str(p),
                build_scene_graph=False,
                build_collision_scene_graph=False,
                load_meshes=False,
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
    _check_numbers(p, urdf)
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
