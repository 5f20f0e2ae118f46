"""Tune every learner on a task with the comparison protocol (``torchpi2/protocol.py``).

"Exploration noise and, when applicable, learning rates were tuned for every individual
algorithm to achieve the best possible numerically stable performance" (Section 5). Every
learner gets the same roll-out budget, the same seeds and the same knobs (noise std on a log grid
over three decades, annealing on/off, reuse k ∈ {0, K/3, K/2} for PI² and PoWER, learning rates
in 2× steps for the gradient learners); the selection rule is the lowest mean final cost after the
budget among stable settings, and the fastest setting to 100× below the start is reported beside
it. Then each chosen setting is confirmed with 10 runs from seed 0 while its main knob (noise std
for PI² and PoWER, learning rate for the gradient learners) is scaled 1/10 … 10× (robustness).

    python experiments/tune.py --task viapoint                  # all exploring learners
    python experiments/tune.py --task reach
    python experiments/tune.py --task arm --dof 10 --budget 3000 # a smaller search budget

Writes to ``experiments/results/``: ``protocol_{label}.md`` (chosen settings with both criteria,
the robustness table, every setting tried), ``protocol_{label}.json`` (the chosen rows, in the
format of ``torchpi2/defaults.py``), ``robustness_{label}.png`` and TensorBoard logs under
``results/tb/protocol_{label}/``; prints the wall time. ``{label}`` is the task, ``arm_{d}``
for the arm.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt

from torchpi2 import protocol, sweep
from torchpi2.jobs import accepted_options
from torchpi2.learners import LEARNERS
from torchpi2.logging import TensorBoardLogger
from torchpi2.plots import robustness_curves
from torchpi2.protocol import Budget, Outcome, Setting
from torchpi2.report import markdown_table
from torchpi2.tasks import TASKS


def edge_note(learner: str, chosen: Setting, tried: list[Outcome]) -> str:
    """Which of the chosen setting's knobs still sit on the edge of what was tried."""
    names = [protocol.main_parameter(learner)]
    if names[0] == "learning_rate":
        names.append("noise_std")
    notes = []
    for name in names:
        side = protocol.on_edge(getattr(chosen, name), [getattr(o.setting, name) for o in tried])
        if side:
            notes.append(
                f"{'σ' if name == 'noise_std' else 'α'} at the {('low', 'high')[side > 0]} edge"
            )
    return ", ".join(notes) or "inside"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=sorted(TASKS), default="viapoint")
    exploring = sorted(name for name, cls in LEARNERS.items() if not cls.differentiates)
    parser.add_argument("--learners", nargs="+", choices=exploring, default=exploring)
    parser.add_argument("--dof", type=int, help="DOFs of the task's robot (passed as dof=)")
    parser.add_argument(
        "--budget", type=int, help="roll-outs per run of the search (default: the task's)"
    )
    parser.add_argument("--out", default="experiments/results")
    sweep.add_arguments(parser)
    args = parser.parse_args()
    if args.dof is not None and "dof" not in accepted_options(TASKS[args.task]):
        parser.error(f"--dof: task {args.task!r} has no choice of DOFs")
    learners = [
        n for n in args.learners if TASKS[args.task].log_reward or not LEARNERS[n].uses_log_reward
    ]
    label = args.task if args.dof is None else f"{args.task}_{args.dof}"
    engine = sweep.engine_from_args(args, f"tune_{label}")
    budget = protocol.budget_for(args.task)
    search_budget = budget if args.budget is None else Budget(args.budget, budget.per_update)
    command = shlex.join(["python", "experiments/tune.py", *sys.argv[1:]])
    start = time.perf_counter()
    # Round by round, all learners at once: one batch of trials (one Ray experiment) per round.
    tried = protocol.search_all(learners, args.task, search_budget, args.dof, engine=engine)
    picks = {name: protocol.select(tried[name]) for name in learners}
    for name in learners:
        print(f"{name}: {len(tried[name])} settings, chose {picks[name][0].setting.describe()}")
    print(f"search: {time.perf_counter() - start:.0f} s", flush=True)
    chosen = protocol.robustness_all(
        {name: picks[name][0].setting for name in learners},
        args.task,
        budget,
        args.dof,
        engine=engine,
    )
    fastest = {name: picks[name][1] for name in learners}
    elapsed = time.perf_counter() - start

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, robust_rows, rows_json = [], [], {}
    for name in learners:
        confirm = dict(chosen[name])[1.0]
        speed_pick = fastest[name]
        same = speed_pick.setting == confirm.setting
        rows.append(
            [
                name,
                confirm.setting.describe(),
                *confirm.cells(),
                "same"
                if same
                else f"**differs**: {speed_pick.setting.describe()} "
                f"({' / '.join(speed_pick.cells())}, search runs)",
                edge_note(name, confirm.setting, tried[name]),
            ]
        )
        rows_json[name] = protocol.row(confirm.setting, budget)
        robust_rows.append([name, *(" / ".join(o.cells()[1:]) for _, o in chosen[name])])
    lines = [
        f"# Comparison protocol on `{label}`",
        "",
        f"`{command}` took {elapsed:.0f} s. Budget {budget.rollouts} roll-outs per run, "
        f"{budget.per_update} per update"
        + ("" if search_budget == budget else f" (search: {search_budget.rollouts})")
        + f"; search {protocol.SEARCH_RUNS} runs from seed {protocol.SEARCH_SEED}, chosen "
        f"setting confirmed with {protocol.CONFIRM_RUNS} runs from seed {protocol.CONFIRM_SEED}. "
        "Rule: lowest mean final cost after the budget among stable settings; the fastest to "
        "100× lower is shown beside it.",
        "",
        "## Chosen settings (confirmation runs)",
        "",
        *markdown_table(
            [
                "learner",
                "setting",
                "roll-outs to 10× lower",
                "to 100× lower",
                "final cost (mean ± std)",
                "fastest to 100× (search)",
                "grid edge",
            ],
            rows,
        ),
        "",
        "## Robustness: main knob scaled (roll-outs to 100× / final cost)",
        "",
        "σ for PI² and PoWER, α for the gradient learners; 10 runs, seed 0.",
        "",
        *markdown_table(["learner", *(f"×{s:g}" for s in protocol.SCALES)], robust_rows),
        "",
        "## Every setting tried (search runs, best first)",
        "",
    ]
    for name in learners:
        ordered = sorted(tried[name], key=lambda o: o.final)
        lines += [
            f"### {name}",
            "",
            *markdown_table(
                ["setting", "to 10×", "to 100×", "final cost", "time"],
                [[o.setting.describe(), *o.cells(), f"{o.seconds:.2f} s"] for o in ordered],
            ),
            "",
        ]
    text = "\n".join(lines)
    (out / f"protocol_{label}.md").write_text(text)
    (out / f"protocol_{label}.json").write_text(json.dumps(rows_json, indent=1) + "\n")
    points = {
        name: [
            (s, o.rollouts_to(100) if o.stable else None, o.final if o.stable else None)
            for s, o in pts
        ]
        for name, pts in chosen.items()
    }
    title = f"Robustness on {label}: both criteria around the tuned setting"
    robustness_curves(points, budget.rollouts, title).savefig(
        out / f"robustness_{label}.png", dpi=80
    )
    plt.close("all")
    board = TensorBoardLogger(out / "tb" / f"protocol_{label}")
    board.log_figure("robustness", robustness_curves(points, budget.rollouts, title), 0)
    board.log_text(
        "protocol",
        "\n".join(lines[: lines.index("## Every setting tried (search runs, best first)")]),
    )
    board.close()
    print("\n".join(lines[: lines.index("## Every setting tried (search runs, best first)")]))
    print(f"wall time {elapsed:.0f} s")


if __name__ == "__main__":
    main()
