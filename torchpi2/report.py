"""Reporting shared by the experiments: speed criteria, table cells, curve figures and logs.

Every experiment reports the same numbers the same way: roll-outs until the mean noiseless cost
first falls 10× / 100× below its start (:func:`rollouts_to`), the final cost as mean ± std over
runs (:func:`mean_std`), the learning curves as PNGs on linear and log cost axes
(:func:`save_curves`) and in TensorBoard (:func:`log_curves`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from torchpi2.learners import History
from torchpi2.logging import Logger
from torchpi2.plots import learning_curves

Curve = tuple[np.ndarray, np.ndarray]
"""(roll-outs ``[U + 1]``, noiseless costs ``[U + 1, R]``) of one learner."""


def curve(history: History) -> Curve:
    """The learning curve of a history as numpy arrays."""
    return np.asarray(history.total_rollouts), history.costs.cpu().numpy()


def rollouts_until(costs: np.ndarray, rollouts: np.ndarray, factor: float) -> int | None:
    """Roll-outs until the mean cost first falls ``factor``× below its start (``None``: never).

    Args:
        costs: ``[U + 1, R]`` noiseless costs, initial first.
        rollouts: ``[U + 1]`` roll-outs per run so far.
        factor: e.g. 10 or 100.
    """
    mean = costs.mean(1)
    hit = np.nonzero(mean <= mean[0] / factor)[0]
    return None if hit.size == 0 else int(rollouts[hit[0]])


def rollouts_to(costs: np.ndarray, rollouts: np.ndarray, factor: float) -> str:
    """:func:`rollouts_until` as a table cell ("—" if never)."""
    hit = rollouts_until(costs, rollouts, factor)
    return "—" if hit is None else str(hit)


def mean_std(values: Sequence[float] | np.ndarray, scale: float = 1.0, digits: int = 3) -> str:
    """``"m ± s"`` of ``values × scale`` with ``digits`` decimals."""
    a = np.asarray(values, dtype=float) * scale
    return f"{a.mean():.{digits}f} ± {a.std():.{digits}f}"


def significant(mean: float, std: float) -> str:
    """``"m ± s"`` with 3 and 2 significant digits."""
    return f"{mean:.3g} ± {std:.2g}"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    """Lines of a markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines


def save_curves(curves: Mapping[str, Curve], path: Path, title: str) -> None:
    """``{path}.png`` (mean ± 1 std, linear cost) and ``{path}_log.png`` (geometric statistics,
    log cost) of the learning curves against roll-outs, log x-axis."""
    for suffix, log_y in (("", False), ("_log", True)):
        figure = learning_curves(curves, title=title, log_y=log_y)
        figure.savefig(path.with_name(path.name + suffix + ".png"), dpi=80)
        plt.close(figure)


def log_curves(board: Logger, curves: Mapping[str, Curve], title: str, prefix: str = "") -> None:
    """Mean cost of each learner against roll-outs (``{prefix}cost/{label}``) and the two curve
    figures (``{prefix}learning_curves``, ``..._log``) in TensorBoard."""
    for label, (rollouts, costs) in curves.items():
        for step, value in zip(rollouts, costs.mean(1), strict=True):
            board.log_scalars({f"{prefix}cost/{label}": float(value)}, int(step))
    board.log_figure(f"{prefix}learning_curves", learning_curves(curves, title=title), 0)
    board.log_figure(
        f"{prefix}learning_curves_log", learning_curves(curves, title=title, log_y=True), 0
    )
