"""Reproduce the learner comparisons of Figures 1 and 2 (Sections 5.1, 5.2).

    python experiments/compare.py --figure 1c     # reach, 15 roll-outs per update
    python experiments/compare.py --figure 1d     # reach, 2 roll-outs per update (no eNAC)
    python experiments/compare.py --figure 2      # via-point, 15 roll-outs, with PoWER
    python experiments/compare.py --figure all
    python experiments/compare.py --figure 2 --dynamics-noise 1   # the stochastic via-point

Each learner runs 30 seeded runs at once (one batch) with its tuned settings
(``torchpi2/settings.json``, chosen by ``experiments/tune.py``) under the comparison protocol of
``torchpi2/protocol.py``: every learner gets the same roll-out budget (the task's), so a learner
that reuses roll-outs gets more updates. Both selection criteria are run: each learner's
final-cost setting and, where it differs, its anytime setting (the row "(anytime)"). Figures 1c
and 2 also show the learners that adapt their own exploration (PI²-CMA, PI^BB, CMA-ES). Figure 1d
has 2 roll-outs per update and the settings of 1c without reuse (they were tuned at K = 15).

Writes to ``experiments/results/`` (``{id}`` is the figure, ``2_noise_1`` with
``--dynamics-noise 1``): ``figure_{id}.md`` (every measure with its 95 % interval over runs,
:mod:`torchpi2.report`) and ``figure_{id}.json`` (the same numbers, which the docs and the
README's summary read); ``figure_{id}.png`` / ``_log.png`` / ``_updates.png`` (the final-cost
settings' learning curves with 95 % bands against roll-outs, log x-axis as the paper, and
against updates), ``figure_{id}_profile.png`` (the performance profile of the final costs),
``figure_{id}_trajectories.png`` (initial movement and each learner's final one, run 0) and
TensorBoard logs under ``results/tb/figure_{id}/``.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from torchpi2 import protocol, report, sweep, sweep_flags
from torchpi2.cli import add_job_flags
from torchpi2.jobs import build
from torchpi2.learners import ADAPTIVE, GRADIENT
from torchpi2.logging import TensorBoardLogger
from torchpi2.study.arguments import TUNED_AT_NOISE, add_out
from torchpi2.tasks.base import EVALUATION_ROLLOUTS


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
        ("pi2", *GRADIENT, *ADAPTIVE),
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
        ("pi2", *GRADIENT, "power", *ADAPTIVE),
        "PI² outperforms the gradient algorithms by roughly an order of magnitude; PoWER and PI² "
        "have the same performance.",
    ),
}


def run(
    figure: Figure,
    runs: int,
    seed: int,
    engine: sweep.Engine,
    noise: float = 0.0,
    criteria: tuple[str, ...] = ("final", "anytime"),
) -> dict[str, dict]:
    """Learn ``figure``'s task with every learner's tuned settings under the protocol's budget,
    one trial per (learner, criterion) on ``engine``: each one's outcome, curve and final
    movement (run 0), keyed by the learner (final-cost setting) and ``"{learner} (anytime)"``
    (its anytime setting, where it differs)."""
    budget = protocol.budget_for(figure.task, figure.rollouts)
    reuse = None if figure.rollouts == budget_default(figure.task) else 0
    settings = protocol.criteria_settings(
        figure.learners, figure.task, None, noise, criteria, reuse
    )
    configs = {
        k: protocol.config(n, figure.task, s, budget, runs, seed, noise=noise)
        for k, (n, s) in settings.items()
    }
    trials = engine.run(list(configs.values()), f"figure-{figure.task}-{figure.rollouts}")
    task = build(next(iter(configs.values()))).task  # for the movements
    results = {}
    for (key, (name, setting)), trial in zip(settings.items(), trials, strict=True):
        outcome = protocol.Outcome(
            setting,
            trial.total_rollouts,
            trial.costs,
            None if trial.ok else trial.status,
            trial.wall_time_s,
        )
        theta = torch.as_tensor(trial.theta, dtype=task.dmp.dtype)
        results[key] = {
            "learner": name,
            "setting": setting,
            "outcome": outcome,
            "curve": (np.asarray(trial.total_rollouts), np.asarray(trial.costs)),
            "final": task.rollout(theta[0][None]),
            "initial": task.rollout(task.initial_theta()[None]),
            "task": task,
            "seconds": trial.wall_time_s,
            "failed": None if trial.ok else trial.status,
        }
    return results


def budget_default(task: str) -> int:
    """The roll-outs per update the task's settings were tuned with."""
    return protocol.budget_for(task).per_update


def table(results: dict[str, dict], budget: int, runs: int) -> tuple[list[str], dict]:
    """The markdown rows of every (learner, criterion) with its measures and intervals, and the
    JSON of the same numbers."""
    measured = report.measure({k: r["curve"] for k, r in results.items()}, budget)
    rows, numbers = [], {}
    for key, r in results.items():
        note = f" (stopped: {r['failed']})" if r["failed"] else ""
        rows.append(
            [
                key,
                r["setting"].describe() + note,
                *report.cells(measured[key]),
                f"{np.asarray(r['curve'][1])[0].mean():.4g}",
                f"{r['seconds']:.1f} s",
            ]
        )
        numbers[key] = {
            **measured[key],
            "learner": r["learner"],
            "setting": r["setting"].describe(),
            "seconds": r["seconds"],
            "failed": r["failed"],
        }
    header = ["learner", "setting", *report.HEADER, "initial cost", "time"]
    return report.markdown_table(header, rows), numbers


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--figure", choices=[*FIGURES, "all"], default="all", help="the comparison to run"
    )
    add_job_flags(
        parser,
        {"runs": 30, "seed": 0, "dynamics_noise": 0.0},
        {"dynamics_noise": TUNED_AT_NOISE},
    )
    add_out(parser, "experiments/results")
    sweep_flags.add_arguments(parser)
    args = parser.parse_args()
    engine = sweep_flags.engine_from_args(args, "compare")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for key in FIGURES if args.figure == "all" else [args.figure]:
        figure = FIGURES[key]
        label = key if not args.dynamics_noise else f"{key}_noise_{args.dynamics_noise:g}"
        start = time.perf_counter()
        results = run(figure, args.runs, args.seed, engine, args.dynamics_noise)
        elapsed = time.perf_counter() - start
        noisy = f", dynamics noise S = {args.dynamics_noise:g}" if args.dynamics_noise else ""
        title = f"Figure {key}: {figure.task}, {figure.rollouts} roll-outs per update{noisy}"
        curves = {k: r["curve"] for k, r in results.items() if "(" not in k}
        report.save_curves(curves, out / f"figure_{label}", title)
        task = next(iter(results.values()))["task"]
        movements = {"initial": next(iter(results.values()))["initial"]}
        movements.update({n: results[n]["final"] for n in curves})
        task.figure(movements).savefig(out / f"figure_{label}_trajectories.png", dpi=80)
        board = TensorBoardLogger(out / "tb" / f"figure_{label}")
        report.log_curves(board, curves, title)
        board.log_figure("trajectories", task.figure(movements), 0)
        budget = protocol.budget_for(figure.task, figure.rollouts)
        rows, numbers = table(results, budget.total_rollouts, args.runs)
        command = shlex.join(["python", "experiments/compare.py", *sys.argv[1:]])
        lines = [
            f"### {title}",
            "",
            f"{args.runs} runs per learner, {budget.total_rollouts} roll-outs per run "
            f"({figure.rollouts} per update), seed {args.seed}; `{command}` took "
            f"{elapsed:.0f} s at load {report.load()}. Every learner's final-cost setting, and "
            "its anytime setting where that differs; 95 % bootstrap intervals over runs "
            "(docs: the protocol's statistics)"
            + (
                f"; the cost of a θ is the mean of {EVALUATION_ROLLOUTS} noisy roll-outs on "
                "fixed draws"
                if args.dynamics_noise
                else ""
            )
            + ".",
            "",
            *rows,
            "",
            f"Paper: {figure.claim}",
            "",
        ]
        meta = {
            "figure": key,
            "task": figure.task,
            "runs": args.runs,
            "seed": args.seed,
            "budget": budget.total_rollouts,
            "per_update": figure.rollouts,
            "dynamics_noise": args.dynamics_noise,
            "command": command,
            "seconds": elapsed,
            "claim": figure.claim,
        }
        report.write_json(out / f"figure_{label}.json", meta, numbers)
        board.log_text("results", "\n".join(lines))
        board.close()
        (out / f"figure_{label}.md").write_text("\n".join(lines))
        print("\n".join(lines), flush=True)


if __name__ == "__main__":
    main()
