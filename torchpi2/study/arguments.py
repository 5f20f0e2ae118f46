"""Argparse types shared by the experiments' and scripts' command lines."""

from __future__ import annotations

import argparse
from pathlib import Path

from torchpi2.cli import argument_type
from torchpi2.options import POSITIVE, POSITIVE_INT

TUNED_AT_NOISE = "the rows tune.py chose at this S where it ran there, else the noiseless ones"
"""What ``--dynamics-noise`` selects in the reproductions that read the settings file."""


positive_int = argument_type(int, POSITIVE_INT)
"""An argparse type: a positive integer (``train.py``'s own type and check)."""

positive_float = argument_type(float, POSITIVE)
"""An argparse type: a number above 0 (``train.py``'s own type and check)."""


def add_out(parser: argparse.ArgumentParser, default: str | Path) -> None:
    """An experiment's ``--out``: the folder its tables and figures are written to."""
    parser.add_argument(
        "--out",
        type=Path,
        default=Path(default),
        help="folder the tables and figures are written to (default: %(default)s)",
    )
