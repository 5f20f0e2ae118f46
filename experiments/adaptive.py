"""The learners that adapt their own exploration (PI²-CMA, PI^BB, CMA-ES, pycma) against goals.

    python experiments/adaptive.py                           # via-point, reach, arm 2/10/50
    python experiments/adaptive.py --tasks viapoint reach arm:2 arm:10
    python experiments/adaptive.py --tasks dog                  # Section 5.4, 100 trials

The goals, from the runs of ``compare.py`` (Figures 1c and 2: reach and via-point) and
``arm_table.py`` (Section 5.3: the d-DOF arm), which run these learners beside PI² and the
gradient learners under the comparison protocol's budget, 30 seeded runs each, both criteria's
settings (``protocol.py``; the adaptive learners' one σ₀ = 300 and their covariance constants
from ``torchpi2/settings.json``): roll-outs to 100× below the start no more than the fastest
gradient learner's (REINFORCE, GPOMDP, eNAC), and a final cost no more than PI²'s. A goal is
"met" or "not met" only where the 95 % bootstrap intervals over runs separate, else "within
noise". Reads ``figure_2.json``, ``figure_1c.json`` and ``arm_table.json`` and writes
``adaptive_{task}.md`` to ``experiments/results/`` (no learning: run those scripts first).
``dog`` instead learns the robot-dog jump (Section 5.4) with PI² and the adaptive learners
through :mod:`torchpi2.study.dog` (30 runs × 100 trials, the task's roll-outs and reuse;
CMA-ES and pycma, on-policy, 10 updates of 10) and reports the jump distance after 100 trials
(``adaptive_dog.md``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from torchpi2 import stats
from torchpi2.cli import add_job_flags
from torchpi2.learners import ADAPTIVE, GRADIENT, LEARNERS
from torchpi2.report import interval_cell, markdown_table, rollouts_cell
from torchpi2.study.arguments import add_out
from torchpi2.study.dog import learn as learn_dog
from torchpi2.study.dog import outcome
from torchpi2.study.spec import TaskSpec

TASKS = (
    TaskSpec("viapoint"),
    TaskSpec("reach"),
    *(TaskSpec("arm", d) for d in (2, 10, 50)),
    TaskSpec("dog"),
)
SOURCES = {"viapoint": "figure_2.json", "reach": "figure_1c.json", "arm": "arm_table.json"}
DOG_LEARNERS = ("pi2", *ADAPTIVE)
DOG_TRIALS = 100


def measured(task: TaskSpec, results: Path) -> tuple[dict, dict]:
    """(meta, {learner key: measures}) of ``task`` from the file its script wrote."""
    data = json.loads((results / SOURCES[task.name]).read_text())
    numbers = data["results"] if task.dof is None else data["results"][str(task.dof)]
    return data["meta"], numbers


def goal(ours: list[float], bound: list[float]) -> str:
    """ "met" where our interval lies wholly below ``bound``'s, "not met" wholly above, else
    "within noise"."""
    return stats.verdict(stats.from_json(ours), stats.from_json(bound), "met", "not met")


def task_table(task: TaskSpec, results: Path) -> str:
    """The goals of the adaptive learners on ``task`` (markdown)."""
    meta, numbers = measured(task, results)
    gradient = {k: v for k, v in numbers.items() if v["learner"] in GRADIENT}
    reached = {k: v for k, v in gradient.items() if v["reached_100"] == v["runs"]}
    fastest = min(reached, key=lambda k: reached[k]["to_100"][0]) if reached else None
    pi2 = numbers["pi2"]
    rows = []
    for key, v in numbers.items():
        if v["learner"] not in ADAPTIVE and v["learner"] != "pi2" and key != fastest:
            continue
        fast = cheap = ""
        if v["learner"] in ADAPTIVE:
            if fastest is None:
                fast = "met (no gradient learner's every run gets there)"
            elif v["reached_100"] < v["runs"]:
                fast = "not met" if v["reached_100"] == 0 else "within noise (not every run)"
            else:
                fast = goal(v["to_100"], numbers[fastest]["to_100"])
            cheap = goal(v["final"], pi2["final"])
        rows.append(
            [
                key,
                v["setting"],
                rollouts_cell(v, 10),
                rollouts_cell(v, 100),
                interval_cell(v["final"]),
                interval_cell(v["anytime"]),
                fast,
                cheap,
                f"{v['seconds']:.1f} s",
            ]
        )
    commands = " and ".join(f"`{c}`" for c in meta.get("commands", [meta.get("command")]))
    bound = "—" if fastest is None else f"{fastest}'s {rollouts_cell(numbers[fastest], 100)}"
    lines = [
        f"### {task.key}",
        "",
        f"{meta['runs']} runs per learner, {meta['budget']} roll-outs per run (15 per update), "
        f"seed {meta['seed']}; from {commands} (`{SOURCES[task.name]}`). "
        f"Goals: 100× lower within the fastest gradient learner's roll-outs ({bound}), final "
        f"cost at most PI²'s ({interval_cell(pi2['final'])}); 95 % bootstrap intervals over "
        "runs, a goal met or not met only where they separate.",
        "",
        *markdown_table(
            (
                "learner",
                "setting",
                "roll-outs to 10× lower",
                "to 100× lower",
                "final cost [95 % CI]",
                "anytime score [95 % CI]",
                "100× goal",
                "final-cost goal",
                "time",
            ),
            rows,
        ),
    ]
    return "\n".join(lines) + "\n"


def dog_table(runs: int, seed: int) -> str:
    """Jump distance after 100 trials of PI² and the adaptive learners on the dog (markdown):
    the task's 10 roll-outs per update, then 5 kept + 5 new for the learners that reuse, 10
    updates of 10 for CMA-ES and pycma (on-policy)."""
    from torchpi2.tasks.dog import Dog

    task = Dog()
    seed_distance = float(task.evaluate_theta(task.initial_theta()[None])["distance"][0])
    rows = []
    for name in DOG_LEARNERS:
        k = Dog.default_rollouts
        updates = None if LEARNERS[name].defaults(Dog)["reuse"] else DOG_TRIALS // k
        r = learn_dog(task, runs, seed, None, track=False, algorithm=name, updates=updates)
        o = outcome(task, r["learner"].theta)
        better = sum(d > seed_distance for d in o["distance"])
        rows.append(
            (
                name,
                f"{r['trials'][-1]}",
                f"{r['config'].noise_std:g}",
                interval_cell(stats.interval(o["distance"]).to_json()),
                f"{min(o['distance']):.3f}",
                f"{better}/{runs}",
                f"{sum(o['success'])}/{runs}",
                interval_cell(stats.interval(r["costs"][-1]).to_json(), 4),
                f"{r['seconds']:.1f} s",
            )
        )
    header = (
        "learner",
        "trials",
        "initial std",
        "distance after the trials [m], mean [95 % CI]",
        "worst run",
        "runs better than the seed",
        "front feet across, torso out",
        "final cost [95 % CI]",
        "time",
    )
    lines = [
        "### dog",
        "",
        f"{runs} runs per learner × 100 trials (10 roll-outs, then 5 kept + 5 new; CMA-ES and "
        f"pycma 10 × 10, no reuse), seed {seed}; `python experiments/adaptive.py --tasks dog`. "
        "The dog explores hip flexion and knee in 0.3–0.8 s only (a per-step std); the adaptive "
        "learners start each DOF at its largest std and explore the whole movement, the "
        f"abduction joints not at all. Seed jump: {seed_distance:.3f} m.",
        "",
        *markdown_table(header, rows),
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    keys = [t.key for t in TASKS]
    parser.add_argument(
        "--tasks", nargs="+", choices=keys, default=keys, help="tasks to compare (default: all)"
    )
    add_job_flags(parser, {"runs": 30, "seed": 0}, {"runs": "runs of the dog (the others: read)"})
    add_out(parser, "experiments/results")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for task in map(TaskSpec.parse, args.tasks):
        if task.name == "dog":
            text = dog_table(args.runs, args.seed)
            (out / "adaptive_dog.md").write_text(text)
        else:
            text = task_table(task, out)
            (out / f"adaptive_{task.label}.md").write_text(text)
        print(text, flush=True)


if __name__ == "__main__":
    main()
