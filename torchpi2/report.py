"""Reporting shared by the experiments: measures with intervals, table cells, figures, logs.

Every experiment reports the same numbers the same way (:mod:`torchpi2.stats`): per learner the
final cost (mean and IQM), the roll-outs until a run's cost is 10× / 100× below its start and the
anytime score, each with its 95 % bootstrap interval over runs, and the probability of ending
below PI² (:func:`measure`, :data:`HEADER`, :func:`cells`, kept as JSON by :func:`write_json`);
the learning curves with 95 % bands as PNGs against roll-outs and updates, on linear and log cost
axes, and the performance profile (:func:`save_curves`), and in TensorBoard (:func:`log_curves`).
The spread printed beside a mean is the sample std.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from torchpi2 import stats
from torchpi2.learners import History
from torchpi2.logging import Logger
from torchpi2.plots import learning_curves, performance_profile

Curve = tuple[np.ndarray, np.ndarray]
"""(roll-outs ``[U + 1]``, noiseless costs ``[U + 1, R]``) of one learner."""


def curve(history: History) -> Curve:
    """The learning curve of a history as numpy arrays."""
    return np.asarray(history.total_rollouts), history.costs.cpu().numpy()


def mean_rollouts_to(costs: np.ndarray, rollouts: np.ndarray, factor: float) -> int | None:
    """Roll-outs until the mean cost first falls ``factor``× below its start (``None``: never).

    Args:
        costs: ``[U + 1, R]`` noiseless costs, initial first.
        rollouts: ``[U + 1]`` roll-outs per run so far.
        factor: e.g. 10 or 100.
    """
    mean = costs.mean(1)
    hit = np.nonzero(mean <= mean[0] / factor)[0]
    return None if hit.size == 0 else int(rollouts[hit[0]])


def mean_std(values: Sequence[float] | np.ndarray, scale: float = 1.0, digits: int = 3) -> str:
    """``"m ± s"`` of ``values × scale`` with ``digits`` decimals (s: the sample std)."""
    a = np.asarray(values, dtype=float) * scale
    return f"{a.mean():.{digits}f} ± {float(stats.std(a)):.{digits}f}"


def significant(mean: float, std: float) -> str:
    """``"m ± s"`` with 3 and 2 significant digits."""
    return f"{mean:.3g} ± {std:.2g}"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    """Lines of a markdown table (three lines of code: ``tabulate``, or pandas' ``to_markdown``
    which needs it, would add a dependency for no gain)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines


def save_curves(curves: Mapping[str, Curve], path: Path, title: str) -> None:
    """The learning curves with 95 % bands: ``{path}.png`` (mean, linear cost) and
    ``{path}_log.png`` (geometric mean, log cost) against roll-outs (log x-axis, the paper's),
    ``{path}_updates.png`` (log cost against updates), and ``{path}_profile.png``, the
    performance profile of the final costs."""
    figures = {
        "": learning_curves(curves, title=title),
        "_log": learning_curves(curves, title=title, log_y=True),
        "_updates": learning_curves(curves, title=title, log_y=True, by="updates"),
        "_profile": performance_profile({k: c[-1] for k, (_, c) in curves.items()}, title),
    }
    for suffix, figure in figures.items():
        figure.savefig(path.with_name(path.name + suffix + ".png"), dpi=80)
        plt.close(figure)


HEADER = [
    "final cost, mean [95 % CI]",
    "IQM [95 % CI]",
    "roll-outs to 10× lower [95 % CI]",
    "to 100× lower [95 % CI]",
    "anytime score [95 % CI]",
    "P(ends below PI²) [95 % CI]",
]
"""The columns of :func:`cells`: each measure over runs with its 95 % bootstrap interval.
Roll-outs to F× lower are the mean over runs, a run that never got there counted as the budget
(then marked ≥, with the runs that got there)."""


def measure(
    curves: Mapping[str, Curve], budget: int, reference: str | None = "pi2"
) -> dict[str, dict]:
    """:func:`torchpi2.stats.summarise` of every learner's curve, with ``"beats_reference"``: the
    probability that a run of it ends below a run of ``reference`` (absent for ``reference``)."""
    out = {name: stats.summarise(c, n, budget) for name, (n, c) in curves.items()}
    if reference is not None and reference in curves:
        finals = {name: np.asarray(c)[-1] for name, (_, c) in curves.items()}
        for name, p in stats.against(finals, reference).items():
            out[name]["beats_reference"] = p
    return out


def interval_cell(value: list[float], digits: int = 3) -> str:
    """``"m [lo, hi]"`` of a JSON interval."""
    m, lo, hi = value
    return f"{m:.{digits}g} [{lo:.{digits}g}, {hi:.{digits}g}]"


def rollouts_cell(summary: dict, factor: int) -> str:
    """Roll-outs to ``factor``× lower: "—" if no run got there, else the interval, marked ≥
    with the runs that got there where some did not."""
    got, runs = summary[f"reached_{factor}"], summary["runs"]
    if got == 0:
        return "— (0 runs)"
    m, lo, hi = summary[f"to_{factor}"]
    cell = f"{m:.0f} [{lo:.0f}, {hi:.0f}]"
    return cell if got == runs else f"≥ {cell} ({got}/{runs} runs)"


def cells(summary: dict) -> list[str]:
    """The :data:`HEADER` cells of one learner's :func:`measure`."""
    beats = summary.get("beats_reference")
    return [
        interval_cell(summary["final"]),
        interval_cell(summary["final_iqm"]),
        rollouts_cell(summary, 10),
        rollouts_cell(summary, 100),
        interval_cell(summary["anytime"]),
        "—" if beats is None else interval_cell(beats, 2),
    ]


def write_json(path: Path, meta: Mapping[str, Any], results: Mapping[str, Any]) -> None:
    """``path``: ``{"meta": …, "results": …}``, the numbers a table and the docs read."""
    path.write_text(json.dumps({"meta": dict(meta), "results": dict(results)}, indent=1) + "\n")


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


def load() -> str:
    """The machine's load averages over 1, 5 and 15 minutes, e.g. ``"1.9, 1.7, 1.5"``."""
    import os

    return ", ".join(f"{x:.1f}" for x in os.getloadavg())
