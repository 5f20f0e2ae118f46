"""Reproduce the learner comparisons of Figures 1 and 2 (Sections 5.1, 5.2).

    python experiments/compare.py --figure 1c     # reach, 15 roll-outs per update
    python experiments/compare.py --figure 1d     # reach, 2 roll-outs per update (no eNAC)
    python experiments/compare.py --figure 2      # via-point, 15 roll-outs, with PoWER
    python experiments/compare.py --figure all

Each learner runs 10 seeded runs at once (one batch) with the tuned settings of
``torchpi2/defaults.py`` (chosen by ``experiments/tune.py``) under the comparison protocol of
``torchpi2/protocol.py``: every learner gets the same roll-out budget (the task's), so a learner
that reuses roll-outs gets more updates. Figures 1c and 2 also show the learners that adapt their
own exploration (PI²-CMA, PI^BB, CMA-ES, their one setting). Figure 1d has 2 roll-outs per update
and the settings of 1c without reuse (they were tuned at K = 15). Writes to
``experiments/results/``: ``figure_{id}.png`` (mean ± 1 std noiseless cost against roll-outs, log
x-axis, as the paper), ``figure_{id}_log.png`` (the same on a log cost axis, geometric statistics),
``figure_{id}_trajectories.png`` (initial movement and each learner's final one, run 0),
``figure_{id}.md`` (roll-outs to get 10× and 100× below the initial cost, final cost mean ± std) and
TensorBoard logs under ``results/tb/figure_{id}/``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch

from torchpi2 import protocol, sweep
from torchpi2.jobs import build
from torchpi2.logging import TensorBoardLogger
from torchpi2.report import log_curves, markdown_table, save_curves

ADAPTIVE = ("pi2cma", "pibb", "cmaes")
"""The learners that adapt their own exploration, with their one setting (not in the paper; on
Figure 1d's 2 roll-outs per update they cannot estimate a covariance)."""


@dataclass(frozen=True)
class Figure:
    task: str
    rollouts: int
    learners: tuple[str, ...]
    claim: str


FIGURES = {
    "1c": Figure(
        "reach",
        15,
        ("pi2", "reinforce", "gpomdp", "enac", *ADAPTIVE),
        "PI² outperforms the gradient algorithms by an order of magnitude.",
    ),
    "1d": Figure(
        "reach",
        2,
        ("pi2", "reinforce", "gpomdp"),
        "With two roll-outs per update PI² still converges much faster, with fluctuations "
        "after convergence.",
    ),
    "2": Figure(
        "viapoint",
        15,
        ("pi2", "reinforce", "gpomdp", "enac", "power", *ADAPTIVE),
        "PI² outperforms the gradient algorithms by roughly an order of magnitude; PoWER and PI² "
        "have the same performance.",
    ),
}


def run(figure: Figure, runs: int, seed: int, engine: sweep.Engine) -> dict[str, dict]:
    """Learn ``figure``'s task with every learner's tuned setting under the protocol's budget,
    one trial per learner on ``engine``; each learner's outcome (both criteria) and its final
    movement (run 0)."""
    budget = protocol.budget_for(figure.task, figure.rollouts)
    settings = {}
    for name in figure.learners:
        settings[name] = protocol.tuned_setting(name, figure.task)
        if figure.rollouts != budget_default(figure.task):
            settings[name] = replace(settings[name], reuse=0)
    configs = {
        n: protocol.config(n, figure.task, s, budget, runs, seed) for n, s in settings.items()
    }
    trials = engine.run(list(configs.values()), f"figure-{figure.task}-{figure.rollouts}")
    task = build(next(iter(configs.values()))).task  # for the movements
    results = {}
    for (name, setting), trial in zip(settings.items(), trials, strict=True):
        outcome = protocol.Outcome(
            setting,
            trial.total_rollouts,
            trial.costs,
            None if trial.ok else trial.status,
            trial.wall_time_s,
        )
        theta = torch.as_tensor(trial.theta, dtype=task.dmp.dtype)
        results[name] = {
            "setting": setting,
            "outcome": outcome,
            "curve": (trial.total_rollouts, trial.costs),
            "final": task.rollout(theta[0][None]),
            "initial": task.rollout(task.initial_theta()[None]),
            "task": task,
            "seconds": trial.wall_time_s,
        }
    return results


def budget_default(task: str) -> int:
    """The roll-outs per update the task's settings were tuned with."""
    return protocol.budget_for(task).per_update


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figure", choices=[*FIGURES, "all"], default="all")
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="experiments/results")
    sweep.add_arguments(parser)
    args = parser.parse_args()
    engine = sweep.engine_from_args(args, "compare")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for key in FIGURES if args.figure == "all" else [args.figure]:
        figure = FIGURES[key]
        results = run(figure, args.runs, args.seed, engine)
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
            o = r["outcome"]
            rows.append(
                [
                    name,
                    o.setting.describe(),
                    *o.cells(),
                    f"{np.asarray(r['curve'][1])[0].mean():.4g}",
                    f"{r['seconds']:.1f} s",
                ]
            )
        header = [
            "learner",
            "setting",
            "roll-outs to 10× lower",
            "to 100× lower",
            "final cost (mean ± std)",
            "initial cost",
            "time",
        ]
        budget = protocol.budget_for(figure.task, figure.rollouts)
        lines = [
            f"### {title}",
            "",
            f"{args.runs} runs per learner, {budget.rollouts} roll-outs per run "
            f"({figure.rollouts} per update), seed {args.seed}; "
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
