"""The comparison protocol's report (``experiments/tune.py``): ``protocol_{label}.md``, the
robustness figure, TensorBoard logs and the chosen rows in the settings file.

:class:`Report` holds what every report of one tuning shares; :func:`write_report` writes one d,
:func:`write_across` the one-setting learners' candidates at every d.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt

from torchpi2 import protocol
from torchpi2.defaults import record
from torchpi2.learners import LEARNERS
from torchpi2.logging import TensorBoardLogger
from torchpi2.plots import robustness_curves
from torchpi2.protocol import Budget, Outcome, Setting
from torchpi2.report import markdown_table

NARROWED = (
    " Narrow search at this d: each learner started from its choice at the previous d "
    "(refinement and edge extensions only), confirmed without the robustness curve."
)
"""The remark of a d searched narrow (``tune.py --narrow``)."""


@dataclass(frozen=True)
class Report:
    """What every report of one tuning shares: the folder ``out``, the ``command`` that ran and
    its wall time ``elapsed`` [s], the budgets, the ``learners`` and those that got one setting
    for every d (``across``)."""

    out: Path
    command: str
    elapsed: float
    budget: Budget
    search_budget: Budget
    learners: list[str]
    across: list[str] = field(default_factory=list)


def edge_note(learner: str, chosen: Setting, tried: list[Outcome]) -> str:
    """Which of the chosen setting's knobs still sit on the edge of what was tried."""
    notes = []
    for name in LEARNERS[learner].knobs:
        side = protocol.on_edge(getattr(chosen, name), [getattr(o.setting, name) for o in tried])
        if side:
            notes.append(
                f"{'σ' if name == 'noise_std' else 'α'} at the {('low', 'high')[side > 0]} edge"
            )
    return ", ".join(notes) or "inside"


def write_across(
    report: Report, task: str, dofs: list[int | None], rows: dict[str, list[list[str]]]
) -> None:
    """``protocol_{task}_across.md``: the one-setting learners' candidates at every d, ``rows``
    of :func:`torchpi2.study.tuning.choose_across`."""
    r = report
    lines = [
        f"# Comparison protocol on `{task}`: one setting for every d",
        "",
        f"`{r.command}` took {r.elapsed:.0f} s. Candidates: each learner's finalists at every d "
        f"searched in full (search budget {r.search_budget.total_rollouts}, then "
        f"{r.budget.total_rollouts} "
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
    (r.out / f"protocol_{task}_across.md").write_text("\n".join(lines))
    print("\n".join(lines))


def write_report(
    report: Report,
    label: str,
    chosen: dict[str, list[tuple[float, Outcome]]],
    *,
    tried: dict[str, list[Outcome]] | None = None,
    finals: dict[str, list[Outcome]] | None = None,
    anytime: dict[str, Outcome] | None = None,
    remark: str = "",
    key: str | None = None,
    settings: Path | None = None,
) -> None:
    """``protocol_{label}.md``, the robustness figure and TensorBoard logs of one d, and the rows
    of both criteria into the settings file ``settings`` under ``key`` (none for a robustness-only
    run, which chose nothing).

    ``chosen`` is each learner's confirmation ``[(scale, outcome)]``, ``tried`` every setting it
    tried, ``finals`` those it was selected from and ``anytime`` the anytime criterion's choice
    (empty for a robustness-only run); ``remark`` ends the report's first paragraph.
    """
    r = report
    tried, finals, anytime = tried or {}, finals or {}, anytime or {}
    rows, robust_rows, rows_json, anytime_json, curves = [], [], {}, {}, {}
    for name in r.learners:
        confirm = dict(chosen[name])[1.0]
        speed_pick = anytime.get(name)
        same = speed_pick is None or speed_pick.setting == confirm.setting
        if name in r.across:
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
        rows_json[name] = protocol.row(confirm.setting, r.budget)
        if speed_pick is not None:
            anytime_json[name] = protocol.row(speed_pick.setting, r.budget)
        if len(chosen[name]) > 1:
            robust_rows.append([name, *(" / ".join(o.cells()[1:]) for _, o in chosen[name])])
            curves[name] = chosen[name]
    lines = [
        f"# Comparison protocol on `{label}`",
        "",
        f"`{r.command}` took {r.elapsed:.0f} s. Budget {r.budget.total_rollouts} roll-outs per "
        "run, "
        f"{r.budget.per_update} per update"
        + (
            ""
            if r.search_budget == r.budget
            else f" (search: {r.search_budget.total_rollouts}, then each learner's "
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
    for name in r.learners:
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
                f"Finalists with the full budget ({r.budget.total_rollouts} roll-outs):",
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
    (r.out / f"protocol_{label}.md").write_text(text)
    if settings is not None:
        record(
            key,
            {n: {"final": r, "anytime": anytime_json.get(n, r)} for n, r in rows_json.items()},
            settings,
        )
    board = TensorBoardLogger(r.out / "tb" / f"protocol_{label}")
    if curves:
        points = {
            name: [
                (s, o.mean_rollouts_to(100) if o.stable else None, o.final if o.stable else None)
                for s, o in pts
            ]
            for name, pts in curves.items()
        }
        title = f"Robustness on {label}: both criteria around the tuned setting"
        robustness_curves(points, r.budget.total_rollouts, title).savefig(
            r.out / f"robustness_{label}.png", dpi=80
        )
        plt.close("all")
        board.log_figure("robustness", robustness_curves(points, r.budget.total_rollouts, title), 0)
    board.log_text("protocol", "\n".join(lines[:summary]))
    board.close()
    print("\n".join(lines[:summary]))
