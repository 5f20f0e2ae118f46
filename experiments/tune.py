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

import matplotlib.pyplot as plt

from torchpi2 import protocol, search, sweep_flags
from torchpi2.defaults import SETTINGS, case, record
from torchpi2.learners import EXPLORING, LEARNERS
from torchpi2.logging import TensorBoardLogger
from torchpi2.options import accepted_options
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


ACROSS_DOFS = ("pi2",)
"""Learners that keep one setting for every d when several ``--dof`` are tuned (the paper's
point for PI²); the others are tuned per d."""


def tune_learners(names, args, dof, search_budget, budget, engine, around=None):
    """The learners' search at ``dof``, round by round with all learners in one batch of trials
    per round (narrow for those in ``around``), then each one's finalists at the full budget if
    the search budget is smaller: ({learner: settings tried}, {learner: settings to select
    from})."""
    tried = search.search_all(
        names, args.task, search_budget, dof, engine=engine, around=around, noise=args.noise
    )
    if search_budget == budget:
        return tried, dict(tried)
    finals = {
        name: search.shortlist(
            name, args.task, tried[name], budget, dof, engine=engine, noise=args.noise
        )
        for name in names
    }
    return tried, finals


def across_dofs(name, args, dofs, finals, budget, engine) -> tuple[Setting, list[list[str]]]:
    """One setting of ``name`` for every d: its finalists at every d (each candidate run where it
    was not yet), then :func:`search.select_across`; with the table of the candidates."""
    candidates = list(dict.fromkeys(o.setting for d in dofs for o in finals[d].get(name, [])))
    for d in dofs:
        have = {o.setting for o in finals[d].get(name, [])}
        missing = [c for c in candidates if c not in have]
        finals[d][name] = [
            *finals[d].get(name, []),
            *protocol.evaluate_all(
                name,
                args.task,
                missing,
                budget,
                protocol.SEARCH_RUNS,
                protocol.SEARCH_SEED,
                d,
                engine,
                "across",
                noise=args.noise,
            ),
        ]
    cases = {d: finals[d][name] for d in dofs}
    chosen, gaps = search.select_across(cases), search.gaps_across(cases)
    rows = []
    for c in candidates:
        outcome = {d: next(o for o in finals[d][name] if o.setting == c) for d in dofs}
        rows.append(
            [
                ("**" + c.describe() + "** (chosen)") if c == chosen else c.describe(),
                *(" / ".join(outcome[d].cells()[1:]) for d in dofs),
                " · ".join(f"{g:.2f}" for g in gaps[c]),
            ]
        )
    return chosen, rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=sorted(TASKS), default="viapoint")
    exploring = sorted(EXPLORING)
    parser.add_argument("--learners", nargs="+", choices=exploring, default=exploring)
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
    parser.add_argument(
        "--dynamics-noise",
        type=float,
        default=0.0,
        metavar="S",
        help="tune on the stochastic task (train.py's --dynamics-noise S); the rows go into the "
        "settings file's case for S, which train.py --dynamics-noise S then runs",
    )
    parser.add_argument("--out", default="experiments/results")
    parser.add_argument(
        "--settings",
        default=str(SETTINGS),
        help="the settings file the chosen rows go into (default: the package's, which "
        "train.py reads)",
    )
    sweep_flags.add_arguments(parser)
    args = parser.parse_args()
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
    across = [n for n in learners if n in ACROSS_DOFS and len(dofs) > 1]
    args.noise = args.dynamics_noise
    suffix = f"_noise_{args.noise:g}" if args.noise else ""
    labels = {d: (args.task if d is None else f"{args.task}_{d}") + suffix for d in dofs}
    engine = sweep_flags.engine_from_args(args, f"tune_{'_'.join(labels.values())}")
    budget = protocol.budget_for(args.task)
    search_budget = budget if args.budget is None else Budget(args.budget, budget.per_update)
    command = shlex.join(["python", "experiments/tune.py", *sys.argv[1:]])
    if args.robustness_only:
        robustness_only(args, learners, dofs, labels, budget, engine, command)
        return
    start = time.perf_counter()
    tried: dict = {d: {} for d in dofs}
    finals: dict = {d: {} for d in dofs}
    pick: dict = {d: {} for d in dofs}
    for i, d in enumerate(dofs):
        t0 = time.perf_counter()
        narrow = d in args.narrow
        # At a narrow d, a one-setting learner's setting is chosen from the DOFs searched in full.
        names = [name for name in learners if not (narrow and name in across)]
        around = None
        if narrow:
            before = dofs[i - 1]
            around = {
                name: pick[before][name]
                if name in pick[before]
                else protocol.select(finals[before][name])[0].setting
                for name in names
            }
        tried[d], finals[d] = tune_learners(names, args, d, search_budget, budget, engine, around)
        for name in names:
            if name not in across:
                pick[d][name] = protocol.select(finals[d][name])[0].setting
            print(
                f"{labels[d]} {name}: {len(tried[d][name])} settings"
                + ("" if name in across else f", chose {pick[d][name].describe()}")
            )
        print(f"{labels[d]}: searched, {time.perf_counter() - t0:.0f} s", flush=True)
    across_rows = {}
    for name in across:
        t0 = time.perf_counter()
        setting, across_rows[name] = across_dofs(name, args, dofs, finals, budget, engine)
        for d in dofs:
            pick[d][name] = setting
        print(
            f"{name}: one setting for every d, {setting.describe()}, "
            f"{time.perf_counter() - t0:.0f} s",
            flush=True,
        )
    chosen: dict = {}
    anytime: dict = {}
    for d in dofs:
        scales = (1.0,) if d in args.narrow else protocol.SCALES
        chosen[d] = search.robustness_all(
            {name: pick[d][name] for name in learners},
            args.task,
            budget,
            d,
            engine=engine,
            scales=scales,
            noise=args.noise,
        )
        anytime[d] = confirm_anytime(
            args.task, learners, finals[d], chosen[d], budget, d, engine, args.noise
        )
        print(f"{labels[d]}: confirmed, {time.perf_counter() - start:.0f} s", flush=True)
    elapsed = time.perf_counter() - start
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for d in dofs:
        write_report(
            out,
            labels[d],
            command,
            elapsed,
            budget,
            search_budget,
            learners,
            tried[d],
            finals[d],
            chosen[d],
            anytime[d],
            across,
            NARROWED if d in args.narrow else "",
            case(args.task, d, args.noise),
            Path(args.settings),
        )
    if across:
        write_across(out, args.task, dofs, across_rows, command, elapsed, search_budget, budget)
    print(f"wall time {elapsed:.0f} s")


def write_across(out, task, dofs, rows, command, elapsed, search_budget, budget) -> None:
    """``protocol_{task}_across.md``: the one-setting learners' candidates at every d."""
    lines = [
        f"# Comparison protocol on `{task}`: one setting for every d",
        "",
        f"`{command}` took {elapsed:.0f} s. Candidates: each learner's finalists at every d "
        f"searched in full (search budget {search_budget.rollouts}, then {budget.rollouts} "
        f"roll-outs per run); each candidate run with the full budget at every d "
        f"({protocol.SEARCH_RUNS} runs from seed {protocol.SEARCH_SEED}). Rule: among the "
        "candidates stable at every d, the lowest mean over d of log10(final / the best "
        "candidate's final at that d).",
        "",
    ]
    for name, table_rows in rows.items():
        lines += [
            f"## {name}",
            "",
            "Cells: roll-outs to 100× lower / final cost; last column: final ÷ the best at each d.",
            "",
            *markdown_table(
                ["setting", *(f"{d} DOFs" for d in dofs), "÷ best at " + ", ".join(map(str, dofs))],
                table_rows,
            ),
            "",
        ]
    (out / f"protocol_{task}_across.md").write_text("\n".join(lines))
    print("\n".join(lines))


NARROWED = (
    " Narrow search at this d: each learner started from its choice at the previous d "
    "(refinement and edge extensions only), confirmed without the robustness curve."
)


def robustness_only(args, learners, dofs, labels, budget, engine, command) -> None:
    """``--robustness-only``: each learner's tuned setting scaled 1/10 … 10×, no search."""
    start = time.perf_counter()
    for d in dofs:
        settings = {name: protocol.tuned_setting(name, args.task, d) for name in learners}
        chosen = search.robustness_all(settings, args.task, budget, d, engine=engine)
        elapsed = time.perf_counter() - start
        remark = " No search: the tuned settings (`torchpi2/settings.json`)."
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        write_report(
            out, f"{labels[d]}_robustness", command, elapsed, budget, budget, learners, {}, {},
            chosen, {}, [], remark,
        )  # fmt: skip
        print(f"{labels[d]}: {elapsed:.0f} s", flush=True)


def confirm_anytime(
    task, learners, finals, chosen, budget, dof, engine, noise=0.0
) -> dict[str, Outcome]:
    """Each learner's best setting by the anytime score among the settings it was selected from
    (``finals``), confirmed on the reporting seeds where it differs from the final-cost choice
    (whose confirmation ``chosen`` holds)."""
    out: dict[str, Outcome] = {}
    jobs = []
    for name in learners:
        confirm = dict(chosen[name])[1.0]
        pick = protocol.select(finals[name])[1].setting if finals.get(name) else confirm.setting
        if pick == confirm.setting:
            out[name] = confirm
        else:
            jobs.append((name, pick))
    outcomes = protocol.evaluate_jobs(
        jobs,
        task,
        budget,
        protocol.CONFIRM_RUNS,
        protocol.CONFIRM_SEED,
        dof,
        engine,
        "anytime",
        noise=noise,
    )
    out.update({name: o for (name, _), o in zip(jobs, outcomes, strict=True)})
    return {name: out[name] for name in learners}


def write_report(
    out,
    label,
    command,
    elapsed,
    budget,
    search_budget,
    learners,
    tried,
    finals,
    chosen,
    anytime,
    across,
    remark,
    key=None,
    settings=None,
) -> None:
    """``protocol_{label}.md``, the robustness figure and TensorBoard logs of one d, and the rows
    of both criteria into the settings file ``settings`` under ``key`` (none for a robustness-only
    run, which chose nothing)."""
    rows, robust_rows, rows_json, anytime_json, curves = [], [], {}, {}, {}
    for name in learners:
        confirm = dict(chosen[name])[1.0]
        speed_pick = anytime.get(name)
        same = speed_pick is None or speed_pick.setting == confirm.setting
        if name in across:
            note = "one setting for every d"
        elif name not in tried:
            note = "—"
        else:
            note = edge_note(name, confirm.setting, tried[name])
        rows.append(
            [
                name,
                confirm.setting.describe(),
                *confirm.cells(),
                confirm.anytime_cell(),
                "same"
                if same
                else f"**differs**: {speed_pick.setting.describe()} "
                f"({' / '.join([*speed_pick.cells(), speed_pick.anytime_cell()])})",
                note,
            ]
        )
        rows_json[name] = protocol.row(confirm.setting, budget)
        if speed_pick is not None:
            anytime_json[name] = protocol.row(speed_pick.setting, budget)
        if len(chosen[name]) > 1:
            robust_rows.append([name, *(" / ".join(o.cells()[1:]) for _, o in chosen[name])])
            curves[name] = chosen[name]
    lines = [
        f"# Comparison protocol on `{label}`",
        "",
        f"`{command}` took {elapsed:.0f} s. Budget {budget.rollouts} roll-outs per run, "
        f"{budget.per_update} per update"
        + (
            ""
            if search_budget == budget
            else f" (search: {search_budget.rollouts}, then each learner's "
            f"{protocol.FINALISTS} best with the full budget)"
        )
        + f"; search {protocol.SEARCH_RUNS} runs from seed {protocol.SEARCH_SEED}, chosen "
        f"setting confirmed with {protocol.CONFIRM_RUNS} runs from seed {protocol.CONFIRM_SEED}. "
        "Rules: lowest mean final cost after the budget among stable settings (the setting "
        "`train.py` runs), and beside it the best mean anytime score (mean log10(cost / start) "
        "over the budget, lower is better), both confirmed on the confirmation runs." + remark,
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
                "anytime score",
                "best anytime score (to 10× / 100× / final / anytime)",
                "grid edge",
            ],
            rows,
        ),
        "",
    ]
    if robust_rows:
        lines += [
            "## Robustness: main knob scaled (roll-outs to 100× / final cost)",
            "",
            "σ for PI² and PoWER, α for the gradient learners; 10 runs, seed 0.",
            "",
            *markdown_table(["learner", *(f"×{s:g}" for s in protocol.SCALES)], robust_rows),
            "",
        ]
    summary = len(lines)
    lines += ["## Every setting tried (search runs, best first)", ""]
    for name in learners:
        if name not in tried:
            continue
        ordered = sorted(tried[name], key=lambda o: o.final)
        lines += [
            f"### {name}",
            "",
            *markdown_table(
                ["setting", "to 10×", "to 100×", "final cost", "anytime", "time"],
                [
                    [o.setting.describe(), *o.cells(), o.anytime_cell(), f"{o.seconds:.2f} s"]
                    for o in ordered
                ],
            ),
            "",
        ]
        if finals[name] is not tried[name]:
            lines += [
                f"Finalists with the full budget ({budget.rollouts} roll-outs):",
                "",
                *markdown_table(
                    ["setting", "to 10×", "to 100×", "final cost", "anytime", "time"],
                    [
                        [o.setting.describe(), *o.cells(), o.anytime_cell(), f"{o.seconds:.2f} s"]
                        for o in sorted(finals[name], key=lambda o: o.final)
                    ],
                ),
                "",
            ]
    text = "\n".join(lines)
    (out / f"protocol_{label}.md").write_text(text)
    if settings is not None:
        record(
            key,
            {n: {"final": r, "anytime": anytime_json.get(n, r)} for n, r in rows_json.items()},
            settings,
        )
    board = TensorBoardLogger(out / "tb" / f"protocol_{label}")
    if curves:
        points = {
            name: [
                (s, o.rollouts_to(100) if o.stable else None, o.final if o.stable else None)
                for s, o in pts
            ]
            for name, pts in curves.items()
        }
        title = f"Robustness on {label}: both criteria around the tuned setting"
        robustness_curves(points, budget.rollouts, title).savefig(
            out / f"robustness_{label}.png", dpi=80
        )
        plt.close("all")
        board.log_figure("robustness", robustness_curves(points, budget.rollouts, title), 0)
    board.log_text("protocol", "\n".join(lines[:summary]))
    board.close()
    print("\n".join(lines[:summary]))


def positive_int(text: str) -> int:
    """An argparse type: a positive integer."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt as err:  # Ctrl-C: a Ray sweep saved its state (see --ray-resume)
        print(str(err) or "interrupted", file=sys.stderr)
        sys.exit(130)
