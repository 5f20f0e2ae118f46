"""Reproduce the learner comparisons of Figures 1 and 2 (Sections 5.1, 5.2).

    python experiments/compare.py --figure 1c     # reach, 15 roll-outs per update, 4 learners
    python experiments/compare.py --figure 1d     # reach, 2 roll-outs per update (no eNAC)
    python experiments/compare.py --figure 2      # via-point, 15 roll-outs, all five learners
    python experiments/compare.py --figure all

Each learner runs 10 seeded runs at once (one batch) with the tuned settings of
``torchpi2/defaults.py``. Writes to ``experiments/results/``: ``figure_{id}.png`` (mean ± 1 std
noiseless cost against roll-outs, log x-axis, as the paper), ``figure_{id}_log.png`` (the same
on a log cost axis, geometric statistics), ``figure_{id}_trajectories.png`` (initial movement
and each learner's final one, run 0), ``figure_{id}.md`` (roll-outs to get 10× and 100× below
the initial cost, final cost mean ± std) and TensorBoard logs under ``results/tb/figure_{id}/``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from torchpi2.jobs import TrainConfig, build
from torchpi2.logging import TensorBoardLogger
from torchpi2.report import curve, log_curves, markdown_table, rollouts_to, save_curves


@dataclass(frozen=True)
class Figure:
    task: str
    rollouts: int
    learners: tuple[str, ...]
    updates: int
    claim: str


FIGURES = {
    "1c": Figure(
        "reach",
        15,
        ("pi2", "reinforce", "gpomdp", "enac"),
        1000,
        "PI² outperforms the gradient algorithms by an order of magnitude.",
    ),
    "1d": Figure(
        "reach",
        2,
        ("pi2", "reinforce", "gpomdp"),
        1000,
        "With two roll-outs per update PI² still converges much faster, with fluctuations "
        "after convergence.",
    ),
    "2": Figure(
        "viapoint",
        15,
        ("pi2", "reinforce", "gpomdp", "enac", "power"),
        1000,
        "PI² outperforms the gradient algorithms by roughly an order of magnitude; PoWER and PI² "
        "have the same performance.",
    ),
}


def run(name: str, figure: Figure, runs: int, seed: int) -> dict:
    """Learn ``figure``'s task with learner ``name``; curves and the final movement."""
    job = build(
        TrainConfig(
            task=figure.task,
            learner=name,
            rollouts=figure.rollouts,
            runs=runs,
            seed=seed,
            updates=figure.updates,
            progress=False,
        )
    )
    history = job.learn()
    task = job.task
    return {
        "config": job.config,
        "curve": curve(history),
        "final": task.rollout(job.learner.theta[0][None]),
        "initial": task.rollout(task.initial_theta()[None]),
        "task": task,
        "seconds": history.wall_time_s,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figure", choices=[*FIGURES, "all"], default="all")
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--updates", type=int, help="override the figure's number of updates")
    parser.add_argument("--out", default="experiments/results")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for key in FIGURES if args.figure == "all" else [args.figure]:
        figure = FIGURES[key]
        if args.updates:
            figure = Figure(
                figure.task, figure.rollouts, figure.learners, args.updates, figure.claim
            )
        results = {name: run(name, figure, args.runs, args.seed) for name in figure.learners}
        title = f"Figure {key}: {figure.task}, {figure.rollouts} roll-outs per update"
        curves = {n: r["curve"] for n, r in results.items()}
        save_curves(curves, out / f"figure_{key}", title)
        task = next(iter(results.values()))["task"]
        movements = {"initial": next(iter(results.values()))["initial"]}
        movements.update({n: r["final"] for n, r in results.items()})
        task.figure(movements).savefig(out / f"figure_{key}_trajectories.png", dpi=80)
        board = TensorBoardLogger(out / "tb" / f"figure_{key}")
        log_curves(board, curves, title)
        board.log_figure("trajectories", task.figure(movements), 0)
        rows = []
        for name, r in results.items():
            (rollouts, costs), c = r["curve"], r["config"]
            rows.append(
                [
                    name,
                    f"{c.noise_std:g}",
                    "—" if c.learning_rate is None else f"{c.learning_rate:g}",
                    rollouts_to(costs, rollouts, 10),
                    rollouts_to(costs, rollouts, 100),
                    f"{costs[0].mean():.4g}",
                    f"{costs[-1].mean():.4g} ± {costs[-1].std():.2g}",
                    f"{r['seconds']:.1f} s",
                ]
            )
        header = [
            "learner",
            "noise std",
            "learning rate",
            "roll-outs to 10× lower",
            "to 100× lower",
            "initial cost",
            "final cost (mean ± std)",
            "time",
        ]
        lines = [
            f"### {title}",
            "",
            f"{args.runs} runs per learner, {figure.updates} updates, seed {args.seed}; "
            f"`python experiments/compare.py --figure {key}`.",
            "",
            *markdown_table(header, rows),
            "",
            f"Paper: {figure.claim}",
            "",
        ]
        board.log_text("results", "\n".join(lines))
        board.close()
        (out / f"figure_{key}.md").write_text("\n".join(lines))
        print("\n".join(lines))


if __name__ == "__main__":
    main()
