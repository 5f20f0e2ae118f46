"""Sweep exploration noise (and the learning rate) per learner and task, as the paper did.

"Exploration noise and, when applicable, learning rates were tuned for every individual
algorithm to achieve the best possible numerically stable performance" (Section 5). Each setting
runs R seeded runs at once; its score is the mean over runs and updates of log10(noiseless cost),
the area under the log learning curve, so it rewards learning fast and ending low. A setting whose
cost becomes NaN/inf or ends above its start is "unstable" and cannot win. PI² is only ever tuned
in its noise.

    python experiments/tune.py --task viapoint                # all learners
    python experiments/tune.py --task reach --learners pi2 enac --updates 500
    python experiments/tune.py --task arm --dof 10 --learners reinforce gpomdp enac \
        --noises 2 5 10 20 --rates 1e-3 1e-2 1e-1 1 10 --enac-rates 1e-6 1e-5 1e-4 1e-3 1e-2

Writes ``experiments/results/tuning_{task}.md`` (``tuning_{task}_{dof}.md`` with ``--dof``; every
setting, best first) and prints the best setting per learner, to be copied into
``torchpi2/defaults.py`` (per-DOF rows are keyed ``"{task}:{dof}"``). ``--noises``, ``--rates``
(REINFORCE, GPOMDP) and ``--enac-rates`` replace the default grids, e.g. to fit a costly task.
"""

from __future__ import annotations

import argparse
import itertools
import math
import shlex
import sys
import time
from pathlib import Path

import torch

from torchpi2.jobs import TrainConfig, accepted_options, build
from torchpi2.learners import LEARNERS, GradientLearner
from torchpi2.tasks import TASKS

NOISES = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0)
RATES = {
    "reinforce": (1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0),
    "gpomdp": (1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0),
    "enac": (1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1),
}


POWER = {"reuse": (5, 10), "reward_temperature": (1e2, 1e3, 1e4, 1e5)}
"""PoWER's extra settings: kept roll-outs and the via-point reward's λ in r̃ = exp(-r/λ)."""


def score(
    learner_name: str, task_name: str, noise_std: float, rate: float | None, extra: dict, args
) -> dict:
    """Learn with one setting; return its score and summary numbers."""
    job = build(
        TrainConfig(
            task=task_name,
            learner=learner_name,
            updates=args.updates,
            rollouts=args.rollouts,
            runs=args.runs,
            seed=args.seed,
            noise_std=noise_std,
            learning_rate=rate,
            reuse=extra.get("reuse", 0),
            dof=args.dof,
            task_options=dict(extra.get("task", {})),
            progress=False,
        )
    )
    history = job.learn()
    if history.failure is not None:
        return {"score": math.inf, "final": math.nan, "status": "unstable (non-finite)"}
    costs = history.costs  # [U + 1, R]
    if not bool(torch.isfinite(costs).all()) or bool((costs[-1] > costs[0]).any()):
        return {"score": math.inf, "final": float(costs[-1].mean()), "status": "unstable"}
    return {
        "score": float(costs.clamp_min(1e-12).log10().mean()),
        "final": float(costs[-1].mean()),
        "status": "ok",
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=sorted(TASKS), default="viapoint")
    exploring = sorted(name for name, cls in LEARNERS.items() if not cls.differentiates)
    parser.add_argument("--learners", nargs="+", choices=exploring, default=exploring)
    parser.add_argument("--updates", type=int, default=300)
    parser.add_argument("--rollouts", type=int, default=15)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1000, help="seed (distinct from the figures')")
    parser.add_argument("--out", default="experiments/results")
    parser.add_argument("--dof", type=int, help="DOFs of the task's robot (passed as dof=)")
    parser.add_argument("--noises", type=float, nargs="+", help=f"noise grid (default {NOISES})")
    parser.add_argument("--rates", type=float, nargs="+", help="REINFORCE/GPOMDP rate grid")
    parser.add_argument("--enac-rates", type=float, nargs="+", help="eNAC learning-rate grid")
    args = parser.parse_args()
    noises = tuple(args.noises) if args.noises else NOISES
    grid = dict(RATES)
    if args.rates:
        grid.update(reinforce=tuple(args.rates), gpomdp=tuple(args.rates))
    if args.enac_rates:
        grid["enac"] = tuple(args.enac_rates)
    label = args.task if args.dof is None else f"{args.task}_{args.dof}"
    if args.dof is not None and "dof" not in accepted_options(TASKS[args.task]):
        parser.error(f"--dof: task {args.task!r} has no choice of DOFs")
    command = shlex.join(["python", "experiments/tune.py", *sys.argv[1:]])
    if TASKS[args.task].log_reward is None and "power" in args.learners:
        args.learners = [name for name in args.learners if name != "power"]
    rows, best = [], {}
    start = time.perf_counter()
    for name in args.learners:
        cls = LEARNERS[name]
        rates = grid.get(name, (None,)) if issubclass(cls, GradientLearner) else (None,)
        extras = [{}]
        if cls.uses_log_reward:
            extras = [
                {"reuse": k, "task": {"reward_temperature": lam}}
                for k, lam in itertools.product(POWER["reuse"], POWER["reward_temperature"])
            ]
        for noise, rate, extra in itertools.product(noises, rates, extras):
            result = score(name, args.task, noise, rate, extra, args)
            rows.append((name, noise, rate, extra, result))
            if result["score"] < best.get(name, (math.inf,))[0]:
                best[name] = (result["score"], noise, rate, extra, result["final"])
    elapsed = time.perf_counter() - start
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    lines = [
        f"# Tuning on `{args.task}`" + ("" if args.dof is None else f", {args.dof} DOFs"),
        "",
        f"{args.runs} runs × {args.updates} updates × {args.rollouts} roll-outs per setting, "
        f"seed {args.seed}; score = mean log10 noiseless cost over updates and runs (lower is "
        f"better). `{command}` took {elapsed:.0f} s.",
        "",
        "| learner | noise std | learning rate | other | score | final cost | status |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, noise, rate, extra, result in sorted(rows, key=lambda r: (r[0], r[4]["score"])):
        lr = "—" if rate is None else f"{rate:g}"
        other = describe(extra)
        lines.append(
            f"| {name} | {noise:g} | {lr} | {other} | {result['score']:.3f} "
            f"| {result['final']:.4g} | {result['status']} |"
        )
    (out / f"tuning_{label}.md").write_text("\n".join(lines) + "\n")
    print(f"best settings on {label} ({elapsed:.0f} s):")
    for name, (value, noise, rate, extra, final) in best.items():
        print(
            f"  {name:10s} noise std {noise:g}  learning rate {rate}  {describe(extra)}  "
            f"score {value:.3f}  final {final:.4g}"
        )


def describe(extra: dict) -> str:
    """PoWER's extra settings as text."""
    if not extra:
        return "—"
    return f"reuse {extra['reuse']}, λ {extra['task']['reward_temperature']:g}"


if __name__ == "__main__":
    main()
