"""The learners that adapt their own exploration (PI²-CMA, PI^BB, CMA-ES) beside PI².

    python experiments/adaptive.py                           # via-point, reach, arm 2/10/50
    python experiments/adaptive.py --tasks viapoint reach arm:2 arm:10
    python experiments/adaptive.py --tasks arm:50 --runs 10
    python experiments/adaptive.py --tasks dog                  # Section 5.4, 100 trials

Every learner runs 10 seeded runs at once (one batch) for 1000 updates × 15 roll-outs, the budget
of Figures 1c and 2 and of the Section 5.3 table, with its defaults: PI² its tuned or task noise,
the adaptive learners their one initial std (``torchpi2.learners.covariance.INITIAL_STD``) on
every task. Writes ``adaptive_{task}.png`` / ``_log.png`` (learning curves) and
``adaptive_{task}.md`` (roll-outs to 10× and 100× below the start, final cost mean ± std, time of
the batch) to ``experiments/results/``, and prints the goals of the comparison: roll-outs to
100× at most the fastest tuned gradient learner's, final cost at most PI²'s best (both from the
README's tables, :data:`REFERENCE`). ``dog`` instead learns the robot-dog jump (Section 5.4) with
PI², PI²-CMA and PI^BB through ``experiments/dog_jump.py`` (10 runs × 100 trials, the task's
roll-outs and reuse) and reports the jump distance after 100 trials (``adaptive_dog.md``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from arm_table import run as run_arm
from compare import Figure
from compare import run as run_1dof
from dog_jump import learn as learn_dog
from dog_jump import outcome

from torchpi2.report import markdown_table, mean_std, rollouts_to, save_curves

LEARNERS = ("pi2", "pi2cma", "pibb", "cmaes")
TASKS = ("viapoint", "reach", "arm:2", "arm:10", "arm:50", "dog")
DOG_LEARNERS = ("pi2", "pi2cma", "pibb")  # cmaes: no roll-out reuse, so not 100 trials
REFERENCE = {
    # task: (fastest tuned gradient learner to 100× lower [roll-outs] and which, PI²'s best
    # final cost after 15 000 roll-outs); README Figure 1c, Figure 2, experiments/results/
    # arm_table.md. On reach no gradient learner gets 100× lower (PI²: 495 roll-outs).
    "viapoint": (30, "enac", 35.63),
    "reach": (None, "none", 3.995e4),
    "arm:2": (210, "reinforce/gpomdp", 9961),
    "arm:10": (315, "reinforce/gpomdp", 2515),
    "arm:50": (300, "gpomdp", 1014),
}


def learn(name: str, task: str, runs: int, updates: int, seed: int) -> dict:
    """One batch of ``runs`` runs of ``name`` on ``task`` (``arm:{d}`` for the d-DOF arm)."""
    if task.startswith("arm:"):
        return run_arm(name, int(task.split(":")[1]), runs, updates, seed)
    return run_1dof(name, Figure(task, 15, (name,), updates, ""), runs, seed)


def dog_table(runs: int, seed: int) -> str:
    """Jump distance after 100 trials of PI², PI²-CMA and PI^BB on the dog (markdown)."""
    from torchpi2.tasks.dog import Dog

    task = Dog()
    seed_distance = float(task.evaluate_theta(task.initial_theta()[None])["distance"][0])
    rows = []
    for name in DOG_LEARNERS:
        r = learn_dog(task, runs, seed, None, track=False, algorithm=name)
        o = outcome(task, r["learner"].theta)
        better = sum(d > seed_distance for d in o["distance"])
        rows.append(
            (
                name,
                f"{r['config'].noise_std:g}",
                mean_std(o["distance"]),
                f"{min(o['distance']):.3f}",
                f"{better}/{runs}",
                f"{sum(o['success'])}/{runs}",
                f"{r['costs'][-1].mean():.0f} ± {r['costs'][-1].std():.0f}",
                f"{r['seconds']:.1f} s",
            )
        )
    header = (
        "learner",
        "initial std",
        "distance after 100 trials [m]",
        "worst run",
        "runs better than the seed",
        "front feet across, torso out",
        "final cost",
        "time",
    )
    lines = [
        "### dog",
        "",
        f"{runs} runs per learner × 100 trials (10 roll-outs, then 5 kept + 5 new), seed {seed}; "
        f"`python experiments/adaptive.py --tasks dog`. Seed jump: {seed_distance:.3f} m.",
        "",
        *markdown_table(header, rows),
    ]
    return "\n".join(lines) + "\n"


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
    runs_flag = "" if args.runs == 10 else f" --runs {args.runs}"
    for task in args.tasks:
        if task == "dog":
            text = dog_table(args.runs, args.seed)
            (out / "adaptive_dog.md").write_text(text)
            print(text, flush=True)
            continue
        results = {n: learn(n, task, args.runs, args.updates, args.seed) for n in args.learners}
        fastest, which, best = REFERENCE[task]
        title = f"{task}: {args.runs} runs, 15 roll-outs per update"
        stem = f"adaptive_{task.replace(':', '_')}"
        save_curves({n: r["curve"] for n, r in results.items()}, out / stem, title)
        rows = []
        for name, r in results.items():
            rollouts, costs = r["curve"]
            to_100 = rollouts_to(costs, rollouts, 100)
            final = float(costs[-1].mean())
            if fastest is None:
                fast = "— (none reaches it)" if to_100 == "—" else "met (none reaches it)"
            else:
                fast = "met" if to_100 != "—" and int(to_100) <= fastest else "not met"
            rows.append(
                (
                    name,
                    f"{r['config'].noise_std:g}",
                    rollouts_to(costs, rollouts, 10),
                    to_100,
                    f"{costs[0].mean():.4g}",
                    f"{final:.4g} ± {costs[-1].std():.2g}",
                    fast,
                    "met" if final <= best else "not met",
                    f"{r['seconds']:.1f} s",
                )
            )
        header = (
            "learner",
            "initial std",
            "roll-outs to 10× lower",
            "to 100× lower",
            "initial cost",
            "final cost (mean ± std)",
            "100× goal",
            "final-cost goal",
            "time",
        )
        lines = [
            f"### {task}",
            "",
            f"{args.runs} runs per learner, {args.updates} updates × 15 roll-outs, seed "
            f"{args.seed}; `python experiments/adaptive.py --tasks {task}{runs_flag}`. Goals: 100× "
            "lower "
            f"within {fastest or '—'} roll-outs (fastest tuned gradient learner: {which}), "
            f"final cost ≤ {best:.4g} (PI²'s best).",
            "",
            *markdown_table(header, rows),
        ]
        text = "\n".join(lines) + "\n"
        (out / f"{stem}.md").write_text(text)
        print(text, flush=True)


if __name__ == "__main__":
    main()
