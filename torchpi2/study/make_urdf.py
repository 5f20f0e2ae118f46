"""Generate the URDF files of the robots used by torchpi2 (``scripts/make_urdf.py``).

Examples::

    python scripts/make_urdf.py planar-arm --dof 10            # writes urdf/planar_arm_10.urdf
    python scripts/make_urdf.py planar-arm --dof 3 --out /tmp/arm.urdf
    python scripts/make_urdf.py planar-arm --dof 50 --out -     # print to stdout
    python scripts/make_urdf.py panda-like                     # writes urdf/panda_like_7.urdf

Each robot is a subcommand; to add one, write a ``_add_<robot>_parser`` function that registers a
subparser whose ``func`` default returns ``(default_path, urdf_text)``, and call it in
:func:`build_parser`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from torchpi2.robots.dh import panda_like_urdf
from torchpi2.robots.planar_arm import planar_arm_urdf
from torchpi2.robots.urdf import urdf_dir
from torchpi2.study.arguments import positive_float, positive_int

URDF_DIR = urdf_dir()
"""Where the URDFs go by default: the repository's ``urdf/`` in a checkout."""

Generator = Callable[[argparse.Namespace], tuple[Path, str]]


def _planar_arm(args: argparse.Namespace) -> tuple[Path, str]:
    # A non-default length gets its own name so it cannot overwrite a checked-in arm.
    suffix = "" if args.total_length == 1.0 else f"_len{args.total_length:g}"
    return (
        URDF_DIR / f"planar_arm_{args.dof}{suffix}.urdf",
        planar_arm_urdf(args.dof, total_length=args.total_length),
    )


def _add_planar_arm_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "planar-arm",
        help="planar serial arm of revolute joints about z",
        description=(
            "Planar arm with DOF revolute joints about z (joint_1..joint_DOF, links "
            "link_1..link_DOF of length TOTAL_LENGTH/DOF), root link 'base' at the origin and a "
            "fixed end-effector link 'ee' at the tip. Joint limits are [-pi, pi]."
        ),
    )
    parser.add_argument(
        "--dof", type=positive_int, required=True, help="number of revolute joints (>= 1)"
    )
    parser.add_argument(
        "--total-length",
        type=positive_float,
        default=1.0,
        help="length of the stretched-out arm in metres (default: 1.0; another value is written to "
        "urdf/planar_arm_DOF_lenTOTAL_LENGTH.urdf unless --out is given)",
    )
    _add_out_argument(parser, "urdf/planar_arm_DOF.urdf")
    parser.set_defaults(func=_planar_arm)


def _add_panda_like_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "panda-like",
        help="7-DOF arm with the Panda's published DH table and joint limits",
        description=(
            "7-DOF arm of revolute joints panda_joint1..7 with the kinematics (modified DH table) "
            "and joint limits Franka Emika publishes for the Panda; fixed links panda_link8 "
            "(flange), panda_hand and panda_hand_tcp. See torchpi2/robots/dh.py."
        ),
    )
    _add_out_argument(parser, "urdf/panda_like_7.urdf")
    parser.set_defaults(func=lambda args: (URDF_DIR / "panda_like_7.urdf", panda_like_urdf()))


def _add_out_argument(parser: argparse.ArgumentParser, default_text: str) -> None:
    parser.add_argument(
        "--out",
        metavar="PATH",
        default=None,
        help=f"file to write, '-' for stdout (default: {default_text} in the repository)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser, with one subcommand per robot."""
    parser = argparse.ArgumentParser(
        prog="make_urdf.py",
        description=(
            "Write the URDF of a torchpi2 robot. The files in urdf/ are generated with this "
            "script and checked in; tests/test_kinematics.py checks they match the generator."
        ),
        epilog="Run 'make_urdf.py ROBOT --help' for the options of one robot.",
    )
    subparsers = parser.add_subparsers(dest="robot", metavar="ROBOT", required=True)
    _add_planar_arm_parser(subparsers)
    _add_panda_like_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Write the URDF the arguments ``argv`` ask for (``sys.argv[1:]`` by default); 0."""
    args = build_parser().parse_args(argv)
    generate: Generator = args.func
    default_path, text = generate(args)
    if args.out == "-":
        sys.stdout.write(text)
        return 0
    path = Path(args.out) if args.out is not None else default_path
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    print(f"wrote {path}", file=sys.stderr)
    return 0
