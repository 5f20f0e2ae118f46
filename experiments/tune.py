"""Tune every learner on a task with the comparison protocol (``torchpi2/protocol.py``).

"Exploration noise and, when applicable, learning rates were tuned for every individual
algorithm to achieve the best possible numerically stable performance" (Section 5). Every
learner gets the same roll-out budget, the same seeds and the same knobs (noise std on a log grid
over three decades, annealing on/off, reuse k ∈ {0, K/3, K/2} for PI² and PoWER, learning rates
in 2× steps for the gradient learners); the selection rule is the lowest mean final cost after the
budget among stable settings, and beside it the best anytime score (the mean over the budget
of log10(cost / start)). Then each chosen setting is confirmed with 10 runs from seed 0 while its
main knob (noise std for PI² and PoWER, learning rate for the gradient learners) is scaled
1/10 … 10× (robustness); the anytime choice is confirmed with the same runs.

    python experiments/tune.py --task viapoint                  # all exploring learners
    python experiments/tune.py --task reach
    python experiments/tune.py --task arm --dof 10 --budget 3000 # a smaller search budget
    python experiments/tune.py --task arm --dof 2 10 50 --budget 3000 --narrow 50  # Section 5.3
    python experiments/tune.py --task viapoint --dynamics-noise 1  # the stochastic via-point

With several ``--dof``, PI² gets one setting for every d (:func:`search.select_across` over its
finalists at each d) and the other learners one per d. ``--narrow D`` searches d = D only around
the previous d's choice (no grid) and confirms it without the robustness curve, where the full
grid does not fit the machine.

Writes to ``experiments/results/``: ``protocol_{label}.md`` (chosen settings with both criteria,
the robustness table, every setting tried), ``robustness_{label}.png`` and TensorBoard logs under
``results/tb/protocol_{label}/``; the chosen rows of both criteria into ``--settings`` (the
package's ``torchpi2/settings.json``, which ``train.py`` reads); prints the wall time.
``{label}`` is the task, ``arm_{d}`` for the arm; with several ``--dof``, also
``protocol_{task}_across.md`` (the one-setting learners' candidates at every d).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from torchpi2 import protocol, search, sweep_flags
from torchpi2.cli import add_job_flags
from torchpi2.defaults import SETTINGS
from torchpi2.learners import EXPLORING, LEARNERS
from torchpi2.options import accepted_options
from torchpi2.protocol import Budget
from torchpi2.study.arguments import add_out, positive_int
from torchpi2.study.tune_report import NARROWED, Report, write_across, write_report
from torchpi2.study.tuning import Tuning, choose_across, confirm, label, search_dofs
from torchpi2.tasks import TASKS


def build_parser() -> argparse.ArgumentParser:
    """The command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--task", choices=sorted(TASKS), default="viapoint", help="the task to tune on"
    )
    exploring = sorted(EXPLORING)
    parser.add_argument(
        "--learners",
        nargs="+",
        choices=exploring,
        default=exploring,
        help="learners to tune (default: every one that explores)",
    )
    parser.add_argument(
        "--dof",
        type=int,
        nargs="+",
        help="DOFs of the task's robot (dof=); with several, PI² gets one setting for all",
    )
    parser.add_argument(
        "--budget",
        type=positive_int,
        help="roll-outs per run of the search (default: the task's); if smaller, each learner's "
        f"{protocol.FINALISTS} best are run again with the full budget before the selection",
    )
    parser.add_argument(
        "--narrow",
        type=int,
        nargs="+",
        default=[],
        metavar="DOF",
        help="DOFs searched only around the previous --dof's choice (refinement and edge "
        "extensions, no grid) and confirmed without the robustness curve, where the grid does "
        "not fit",
    )
    parser.add_argument(
        "--robustness-only",
        action="store_true",
        help="no search: the robustness curves of the tuned settings (torchpi2/settings.json), "
        "e.g. at a d whose narrow search skipped them; writes protocol_{label}_robustness.md",
    )
    add_job_flags(
        parser,
        {"dynamics_noise": 0.0},
        {
            "dynamics_noise": "the rows go into the settings file's case for S, which train.py "
            "--dynamics-noise S then runs"
        },
    )
    add_out(parser, "experiments/results")
    parser.add_argument(
        "--settings",
        default=str(SETTINGS),
        help="the settings file the chosen rows go into (default: the package's, which "
        "train.py reads)",
    )
    sweep_flags.add_arguments(parser)
    return parser


def plan(parser: argparse.ArgumentParser, args: argparse.Namespace) -> Tuning:
    """The tuning the checked arguments ask for (``parser.error`` on bad ones)."""
    dofs = args.dof or [None]
    if args.dof is not None and "dof" not in accepted_options(TASKS[args.task]):
        parser.error(f"--dof: task {args.task!r} has no choice of DOFs")
    if len(set(dofs)) != len(dofs):
        parser.error("--dof: each d once")
    if not set(args.narrow) <= set(dofs) or (args.narrow and dofs[0] in args.narrow):
        parser.error(
            "--narrow: DOFs among --dof, not the first (it is narrowed around the one before)"
        )
    learners = [n for n in args.learners if LEARNERS[n].unsuitable(TASKS[args.task]) is None]
    labels = "_".join(label(args.task, d, args.dynamics_noise) for d in dofs)
    engine = sweep_flags.engine_from_args(args, f"tune_{labels}")
    budget = protocol.budget_for(args.task)
    search_budget = budget if args.budget is None else Budget(args.budget, budget.per_update)
    return Tuning(
        args.task, dofs, learners, budget, search_budget, engine, args.narrow, args.dynamics_noise
    )


def main() -> None:
    parser = build_parser()
    args = parser.parse_args()
    tuning = plan(parser, args)
    command = shlex.join(["python", "experiments/tune.py", *sys.argv[1:]])
    if args.robustness_only:
        robustness_only(tuning, Path(args.out), command)
        return
    start = time.perf_counter()
    found = search_dofs(tuning)
    across_rows = choose_across(tuning, found)
    chosen, anytime = confirm(tuning, found, start)
    elapsed = time.perf_counter() - start
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t = tuning
    report = Report(out, command, elapsed, t.budget, t.search_budget, t.learners, t.across)
    for d in t.dofs:
        write_report(
            report,
            t.label(d),
            chosen[d],
            tried=found.tried[d],
            finals=found.finals[d],
            anytime=anytime[d],
            remark=NARROWED if d in t.narrow else "",
            key=t.case(d),
            settings=Path(args.settings),
        )
    if t.across:
        write_across(report, t.task, t.dofs, across_rows)
    print(f"wall time {elapsed:.0f} s")


def robustness_only(tuning: Tuning, out: Path, command: str) -> None:
    """``--robustness-only``: each learner's tuned setting scaled 1/10 … 10×, no search."""
    t, start = tuning, time.perf_counter()
    for d in t.dofs:
        settings = {name: protocol.tuned_setting(name, t.task, d) for name in t.learners}
        chosen = search.robustness_all(settings, t.task, t.budget, d, engine=t.engine)
        elapsed = time.perf_counter() - start
        remark = " No search: the tuned settings (`torchpi2/settings.json`)."
        out.mkdir(parents=True, exist_ok=True)
        report = Report(out, command, elapsed, t.budget, t.budget, t.learners)
        write_report(report, f"{t.label(d)}_robustness", chosen, remark=remark)
        print(f"{t.label(d)}: {elapsed:.0f} s", flush=True)


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt as err:  # Ctrl-C: a Ray sweep saved its state (see --ray-resume)
        print(str(err) or "interrupted", file=sys.stderr)
        sys.exit(130)
