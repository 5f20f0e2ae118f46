"""The learners that adapt their own exploration (PI²-CMA, PI^BB, CMA-ES) beside PI².

    python experiments/adaptive.py                           # via-point, reach, arm 2/10/50
    python experiments/adaptive.py --tasks viapoint reach arm:2 arm:10
    python experiments/adaptive.py --tasks arm:50 --runs 10

Every learner runs 10 seeded runs at once (one batch) for 1000 updates × 15 roll-outs, the budget
of Figures 1c and 2 and of the Section 5.3 table, with its defaults: PI² its tuned or task noise,
the adaptive learners their one initial std (``torchpi2.learners.covariance.INITIAL_STD``) on
every task. Writes ``adaptive_{task}.png`` / ``_log.png`` (learning curves) and
``adaptive_{task}.md`` (roll-outs to 10× and 100× below the start, final cost mean ± std, time of
the batch) to ``experiments/results/``, and prints the goals of the comparison: roll-outs to
100× at most the fastest tuned gradient learner's, final cost at most PI²'s best (both from the
README's tables, :data:`REFERENCE`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from arm_table import run as run_arm
from compare import Figure, rollouts_to
from compare import run as run_1dof

from torchpi2.plots import learning_curves

LEARNERS = ("pi2", "pi2cma", "pibb", "cmaes")
TASKS = ("viapoint", "reach", "arm:2", "arm:10", "arm:50")
REFERENCE = {
    # task: (fastest tuned gradient learner to 100× lower [roll-outs] and which, PI²'s best
    # final cost after 15 000 roll-outs); README Figure 1c, Figure 2, experiments/results/
    # arm_table.md. On reach no gradient learner gets 100× lower (PI²: 495 roll-outs).
    "viapoint": (30, "enac", 35.63),
    "reach": (None, "none", 3.995e4),
    "arm:2": (210, "reinforce/gpomdp", 9960),
    "arm:10": (315, "reinforce/gpomdp", 2520),
    "arm:50": (300, "gpomdp", 1010),
}


def learn(name: str, task: str, runs: int, updates: int, seed: int) -> dict:
    """One batch of ``runs`` runs of ``name`` on ``task`` (``arm:{d}`` for the d-DOF arm)."""
    if task.startswith("arm:"):
        return run_arm(name, int(task.split(":")[1]), runs, updates, seed)
    return run_1dof(name, Figure(task, 15, (name,), updates, ""), runs, seed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS))
    parser.add_argument("--learners", nargs="+", default=list(LEARNERS))
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--updates", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="experiments/results")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for task in args.tasks:
        results = {n: learn(n, task, args.runs, args.updates, args.seed) for n in args.learners}
        fastest, which, best = REFERENCE[task]
        title = f"{task}: {args.runs} runs, 15 roll-outs per update"
        curves = {n: (r["rollouts"], r["costs"]) for n, r in results.items()}
        stem = f"adaptive_{task.replace(':', '_')}"
        learning_curves(curves, title=title).savefig(out / f"{stem}.png", dpi=80)
        learning_curves(curves, title=title, log_y=True).savefig(out / f"{stem}_log.png", dpi=80)
        lines = [
            f"### {task}",
            "",
            f"{args.runs} runs per learner, {args.updates} updates × 15 roll-outs, seed "
            f"{args.seed}; `python experiments/adaptive.py --tasks {task}`. Goals: 100× lower "
            f"within {fastest or '—'} roll-outs (fastest tuned gradient learner: {which}), "
            f"final cost ≤ {best:.4g} (PI²'s best).",
            "",
            "| learner | initial std | roll-outs to 10× lower | to 100× lower | initial cost "
            "| final cost (mean ± std) | 100× goal | final-cost goal | time |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for name, r in results.items():
            costs, rollouts = r["costs"], r["rollouts"]
            to_100 = rollouts_to(costs, rollouts, 100)
            final = float(costs[-1].mean())
            if fastest is None:
                fast = "— (none reaches it)" if to_100 == "—" else "met (none reaches it)"
            else:
                fast = "met" if to_100 != "—" and int(to_100) <= fastest else "not met"
            lines.append(
                f"| {name} | {r['config'].noise:g} | {rollouts_to(costs, rollouts, 10)} "
                f"| {to_100} | {costs[0].mean():.4g} | {final:.4g} ± {costs[-1].std():.2g} "
                f"| {fast} | {'met' if final <= best else 'not met'} | {r['seconds']:.1f} s |"
            )
        text = "\n".join(lines) + "\n"
        (out / f"{stem}.md").write_text(text)
        print(text, flush=True)


if __name__ == "__main__":
    main()
