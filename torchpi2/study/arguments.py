"""Argparse types shared by the experiments' and scripts' command lines."""

from __future__ import annotations

import argparse

TUNED_AT_NOISE = "the rows tune.py chose at this S where it ran there, else the noiseless ones"
"""What ``--dynamics-noise`` selects in the reproductions that read the settings file."""


def positive_int(text: str) -> int:
    """An argparse type: a positive integer."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def positive_float(text: str) -> float:
    """An argparse type: a number above 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {value}")
    return value
