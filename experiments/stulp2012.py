"""Stulp & Sigaud (ICML 2012), PI²-CMA: exploration that finds its own magnitude, reproduced.

    python experiments/stulp2012.py                   # the three parts below, about 2 minutes
    python experiments/stulp2012.py --parts goal ablation

- ``goal``: PI²-CMA with its published constants on the 10-DOF via-point arm (``--task arm
  --dof 10``, 10 basis functions, K = 10, 300 updates, 3 runs from seed 0) from σ₀ = 10, 100 and
  1000 (λ_init = σ₀² = 1e2, 1e4, 1e6): the largest exploration std at the end (the square root
  of the largest eigenvalue of Σ_d, mean over DOFs and runs) should be within a factor 3 across
  the starts, and every start should cut the cost at least 10×.
- ``ablation``: the same set-up for each of PI²-CMA's constants changed alone (covariance
  learning rate, absolute floor, relative floor, cap, mean update), the bounds before this
  version, and PI^BB (adapted, and with dmpbbo's covariance decay).
- ``paper``: the paper's set-up as far as it states it (10-DOF via-point arm, 5 basis functions
  per DOF, K = 10, λ_init ∈ {1e2, 1e4, 1e6}, 200 updates; 10 runs here, seed 0): the exploration
  magnitude (the largest std, whose square is the largest eigenvalue of Σ, the unit of λ_init)
  against updates per λ_init (their figure of exploration magnitudes), and the final costs of
  PI²-CMA against PI² with constant exploration (one draw held for the roll-out) and with the
  time-varying exploration of Theodorou et al. (a new draw when the most active basis function
  changes), both without annealing.

Final costs are given as geometric means with 95 % t-intervals of log10 cost over the runs;
"lower" only where the intervals separate. No roll-out reuse anywhere. Writes
``stulp2012_goal.md``, ``stulp2012_ablation.md``, ``stulp2012_paper.md`` and
``stulp2012_paper.png`` to ``experiments/results/``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import torch
from scipy import stats

from torchpi2.cli import add_job_flags
from torchpi2.jobs import TrainConfig, build
from torchpi2.learners import Callback, CovarianceLearner, History, Learner
from torchpi2.report import markdown_table
from torchpi2.study.arguments import add_out

STARTS = (10.0, 100.0, 1000.0)
"""σ₀ of the three starts, λ_init = σ₀²."""
PARTS = ("goal", "ablation", "paper")
OLD_BOUNDS = {
    "covariance_learning_rate": 0.5,
    "min_std_fraction": 0.01,
    "max_std_fraction": 1.0,
    "relative_floor": 0.0,
}
"""The bounds and rate before this version: std in [0.01 σ₀, σ₀], λ = 0.5, no relative floor."""
ABLATION: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("published (λ_cov 1, relative floor 0.01, no cap)", "pi2cma", {}),
    ("λ_cov 0.5", "pi2cma", {"covariance_learning_rate": 0.5}),
    ("λ_cov 0.2", "pi2cma", {"covariance_learning_rate": 0.2}),
    ("absolute floor 1e-4 σ₀", "pi2cma", {"min_std_fraction": 1e-4}),
    ("absolute floor 1e-2 σ₀", "pi2cma", {"min_std_fraction": 1e-2}),
    ("no relative floor", "pi2cma", {"relative_floor": 0.0}),
    ("cap at σ₀", "pi2cma", {"max_std_fraction": 1.0}),
    ("cap at 10 σ₀", "pi2cma", {"max_std_fraction": 10.0}),
    ("PI²'s mean update (variant pi2)", "pi2cma", {"variant": "pi2"}),
    ("the bounds before (std in [0.01 σ₀, σ₀], λ_cov 0.5)", "pi2cma", OLD_BOUNDS),
    ("the old default: bounds before, variant pi2", "pi2cma", {**OLD_BOUNDS, "variant": "pi2"}),
    ("PI^BB, published", "pibb", {}),
    ("PI^BB, covariance decay γ 0.95 (dmpbbo)", "pibb", {"covariance_decay": 0.95}),
)  # fmt: skip
"""(label, learner, learner options) of the ablation rows."""


class Spectrum(Callback):
    """Records each run's largest exploration std after every update, ``[R]`` per update: the
    square root of the largest eigenvalue of Σ_d, mean over the explored DOFs (the learner's
    ``learner/std_max`` metric); σ for a learner without a covariance."""

    def __init__(self) -> None:
        self.largest: list[np.ndarray] = []

    def record(self, learner: Learner) -> None:
        if isinstance(learner, CovarianceLearner):
            variances = learner.variances[:, learner.explored]  # [R, d, p]
            values = variances.max(-1).values.sqrt().mean(-1)  # [R]
        else:
            values = learner.current_std().max().expand(learner.runs)
        self.largest.append(values.cpu().numpy())

    def before_update(self, learner: Learner) -> None:
        if not self.largest:
            self.record(learner)

    def after_update(self, learner: Learner, metrics: dict, history: History) -> None:
        self.record(learner)


def learn(
    learner: str,
    sigma0: float,
    updates: int,
    runs: int,
    seed: int,
    options: dict[str, Any],
    n_basis: int | None = None,
    exploration: str | None = None,
) -> tuple[np.ndarray, np.ndarray, float]:
    """One batch of runs on the 10-DOF arm with K = 10: (costs ``[U + 1, R]``, largest std
    ``[U + 1, R]`` (:class:`Spectrum`), seconds)."""
    config = TrainConfig(
        task="arm",
        learner=learner,
        updates=updates,
        rollouts=10,
        noise_std=sigma0,
        anneal=False,
        reuse=0,
        exploration=exploration,
        runs=runs,
        seed=seed,
        task_options={"dof": 10} if n_basis is None else {"dof": 10, "n_basis": n_basis},
        learner_options=options,
        progress=False,
    )
    job = build(config)
    spectrum = Spectrum()
    start = time.perf_counter()
    history = job.learn(callbacks=[spectrum])
    return history.costs.cpu().numpy(), np.stack(spectrum.largest), time.perf_counter() - start


def geometric(values: np.ndarray) -> tuple[float, float, float]:
    """Geometric mean of positive ``values`` and its 95 % t-interval (of log10 values)."""
    logs = np.log10(values)
    half = stats.t.ppf(0.975, len(logs) - 1) * logs.std(ddof=1) / np.sqrt(len(logs))
    return 10 ** logs.mean(), 10 ** (logs.mean() - half), 10 ** (logs.mean() + half)


def interval(values: np.ndarray) -> str:
    """``"g (lo–hi)"`` of :func:`geometric`."""
    g, lo, hi = geometric(values)
    return f"{g:.3g} ({lo:.3g}–{hi:.3g})"


def starts_row(learner: str, options: dict[str, Any], runs: int, seed: int) -> dict[str, Any]:
    """The goal's measurement for one configuration: per σ₀, the final largest std (mean over
    runs), the cost reduction of the mean cost, and the time."""
    stds, cuts, seconds = [], [], 0.0
    for sigma0 in STARTS:
        costs, largest, took = learn(learner, sigma0, 300, runs, seed, options)
        stds.append(float(largest[-1].mean()))
        cuts.append(float(costs[0].mean() / costs[-1].mean()))
        seconds += took
    spread = max(stds) / min(stds)
    return {"stds": stds, "cuts": cuts, "spread": spread, "seconds": seconds}


def starts_cells(row: dict[str, Any]) -> list[str]:
    """Table cells of :func:`starts_row`."""
    return [
        " / ".join(f"{s:.3g}" for s in row["stds"]),
        f"{row['spread']:.2f}",
        " / ".join(f"{c:.3g}×" for c in row["cuts"]),
        "met" if row["spread"] <= 3 and min(row["cuts"]) >= 10 else "not met",
        f"{row['seconds']:.0f} s",
    ]


STARTS_HEADER = (
    "largest std at the end, σ₀ = 10 / 100 / 1000",
    "spread (max ÷ min)",
    "cost cut (start ÷ end)",
    "goal (spread ≤ 3, every cut ≥ 10×)",
    "time",
)


def goal(runs: int, seed: int, command: str) -> str:
    """``stulp2012_goal.md``: PI²-CMA's published constants from the three starts."""
    row = starts_row("pi2cma", {}, runs, seed)
    lines = [
        "### PI²-CMA from σ₀ = 10, 100, 1000 on the 10-DOF arm",
        "",
        f"`{command}`: 10-DOF via-point arm, 10 basis functions per DOF, K = 10, 300 updates, "
        f"{runs} runs from seed {seed}, the published constants (covariance learning rate 1, "
        "eigenvalues ≥ 0.01 × the largest, no absolute floor, no cap, Stulp & Sigaud's "
        "averaging). Largest std: the square root of the largest eigenvalue of Σ_d, mean over "
        "DOFs and runs; cost cut: the mean cost at the start ÷ at the end.",
        "",
        *markdown_table(STARTS_HEADER, [starts_cells(row)]),
    ]
    return "\n".join(lines) + "\n"


def ablation(runs: int, seed: int, command: str) -> str:
    """``stulp2012_ablation.md``: each constant changed alone, the same measurement."""
    rows = []
    for label, learner, options in ABLATION:
        row = starts_row(learner, options, runs, seed)
        rows.append([label, *starts_cells(row)])
        print(label, rows[-1][1:], flush=True)
    lines = [
        "### The constants one at a time",
        "",
        f"`{command}`: as the goal's table (10-DOF arm, K = 10, 300 updates, {runs} runs from "
        f"seed {seed}), PI²-CMA with one constant changed from the published ones, then PI^BB.",
        "",
        *markdown_table(("configuration", *STARTS_HEADER), rows),
    ]
    return "\n".join(lines) + "\n"


PAPER_LEARNERS = (
    ("PI²-CMA", "pi2cma", None),
    ("PI², constant exploration", "pi2", "constant"),
    ("PI², time-varying exploration", "pi2", "active"),
)


PAPER_HEADER = (
    "learner",
    "λ_init",
    "start cost",
    "final cost (95 % interval)",
    "largest std at the end",
    "its square (λ_init's unit)",
    "time",
)


def paper(runs: int, seed: int, out: Path, command: str) -> str:
    """``stulp2012_paper.md`` and the two figures: the paper's set-up."""
    results = {}
    for label, learner, exploration in PAPER_LEARNERS:
        for sigma0 in STARTS:
            results[label, sigma0] = learn(learner, sigma0, 200, runs, seed, {}, 5, exploration)
    rows = []
    for (label, sigma0), (costs, largest, took) in results.items():
        rows.append(
            [
                label,
                f"1e{round(2 * np.log10(sigma0))}",
                f"{float(costs[0].mean()):.3g}",
                interval(costs[-1]),
                f"{float(largest[-1].mean()):.3g}",
                f"{float(largest[-1].mean()) ** 2:.3g}",
                f"{took:.1f} s",
            ]
        )
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    colours = dict(zip(STARTS, ("tab:blue", "tab:orange", "tab:green"), strict=True))
    styles = dict(zip((p[0] for p in PAPER_LEARNERS), ("-", "--", ":"), strict=True))
    for (label, sigma0), (costs, largest, _) in results.items():
        name = f"{label}, λ_init 1e{round(2 * np.log10(sigma0))}"
        kw = {"color": colours[sigma0], "linestyle": styles[label], "label": name}
        if label == "PI²-CMA":
            axes[0].semilogy(largest.mean(1), **kw)
        axes[1].semilogy(np.exp(np.log(costs).mean(1)), **kw)
    axes[0].set(xlabel="update", ylabel="largest std (mean over DOFs and runs)")
    axes[0].set_title("PI²-CMA: exploration magnitude")
    axes[1].set(xlabel="update", ylabel="cost (geometric mean over runs)")
    axes[1].set_title("Cost")
    for ax in axes:
        ax.legend(fontsize=6)
    figure.tight_layout()
    figure.savefig(out / "stulp2012_paper.png", dpi=80)
    plt.close(figure)
    lines = [
        "### Stulp & Sigaud 2012's set-up",
        "",
        f"`{command}`: 10-DOF via-point arm, 5 basis functions per DOF, K = 10, 200 updates, "
        f"{runs} runs from seed {seed}, no annealing; Σ₀ = λ_init I. Final cost: geometric mean "
        "(95 % interval) over runs; largest std: the square root of the largest eigenvalue of Σ_d "
        "at the end, mean over DOFs and runs (σ₀ for PI²), and its square, in the unit of "
        "λ_init. Figure: `experiments/results/stulp2012_paper.png`.",
        "",
        *markdown_table(PAPER_HEADER, rows),
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--parts", nargs="+", choices=PARTS, default=list(PARTS), help="parts to run (default: all)"
    )
    parser.add_argument("--paper-runs", type=int, default=10, help="runs of the paper's set-up")
    add_job_flags(parser, {"runs": 3, "seed": 0}, {"runs": "runs of goal and ablation"})
    add_out(parser, "experiments/results")
    args = parser.parse_args()
    if args.runs < 2 or args.paper_runs < 2:
        parser.error("--runs and --paper-runs: at least 2 (for the intervals)")
    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for part in args.parts:
        command = f"python experiments/stulp2012.py --parts {part}"
        if part == "goal":
            text = goal(args.runs, args.seed, command)
        elif part == "ablation":
            text = ablation(args.runs, args.seed, command)
        else:
            text = paper(args.paper_runs, args.seed, out, command)
        (out / f"stulp2012_{part}.md").write_text(text)
        print(text, flush=True)


if __name__ == "__main__":
    main()
