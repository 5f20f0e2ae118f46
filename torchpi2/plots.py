"""Matplotlib figures of roll-outs and learning curves (headless: the Agg back-end)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from torch import Tensor

from torchpi2.dmp import Rollout


def trajectories(
    times: Tensor,
    rollouts: Mapping[str, Rollout],
    markers: Sequence[tuple[float, float]] = (),
    dof: int = 0,
) -> Figure:
    """Position and velocity of one DOF against time (as the paper's Figure 1a,b and 2a).

    Args:
        times: ``[T]`` seconds.
        rollouts: label → roll-out whose trajectories are ``[T, d]``.
        markers: (time, position) points drawn on the position plot, e.g. a via-point.
        dof: which DOF to draw.
    """
    fig, (ax_pos, ax_vel) = plt.subplots(1, 2, figsize=(9, 3.4), constrained_layout=True)
    t = times.detach().cpu().numpy()
    for label, rollout in rollouts.items():
        ax_pos.plot(t, rollout.position[:, dof].detach().cpu().numpy(), label=label)
        ax_vel.plot(t, rollout.velocity[:, dof].detach().cpu().numpy(), label=label)
    for when, where in markers:
        ax_pos.plot([when], [where], "ko")
        ax_pos.annotate("G", (when, where), textcoords="offset points", xytext=(5, -12))
    ax_pos.set(xlabel="Time [s]", ylabel="Position [rad]")
    ax_vel.set(xlabel="Time [s]", ylabel="Velocity [rad/s]")
    ax_pos.legend()
    return fig


def learning_curves(
    curves: Mapping[str, tuple[np.ndarray, np.ndarray]],
    title: str = "",
    log_y: bool = False,
) -> Figure:
    """Mean ± 1 std of the noiseless cost against roll-outs, log x-axis (Figures 1c,d, 2b, 3, 4b).

    Args:
        curves: label → (roll-outs ``[U + 1]``, costs ``[U + 1, R]``).
        title: figure title.
        log_y: also use a log cost axis.
    """
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    for label, (rollouts, costs) in curves.items():
        mean, std = costs.mean(1), costs.std(1)
        x = np.maximum(rollouts, 1)
        ax.plot(x, mean, label=label)
        ax.fill_between(
            x, np.maximum(mean - std, 1e-12 if log_y else -np.inf), mean + std, alpha=0.2
        )
    ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    ax.set(xlabel="Number of roll-outs", ylabel="Cost", title=title)
    ax.legend()
    return fig
