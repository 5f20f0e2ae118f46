"""The steps of the comparison protocol's tuning (``experiments/tune.py``): search every learner
at every d, one setting of the one-setting learners for every d, then confirm the choices.

Each step prints its progress and its wall time, as ``tune.py`` shows it; :mod:`~torchpi2.study.
tune_report` writes what they found.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from torchpi2 import protocol, search
from torchpi2.defaults import case
from torchpi2.protocol import Budget, Outcome, Setting
from torchpi2.study.spec import TaskSpec
from torchpi2.sweep import Engine

ACROSS_DOFS = ("pi2",)
"""Learners that keep one setting for every d when several ``--dof`` are tuned (the paper's
point for PI²); the others are tuned per d."""


def label(task: str, dof: int | None, noise: float = 0.0) -> str:
    """The file label of a tuning case: ``arm_10``, ``viapoint_noise_1``."""
    return TaskSpec(task, dof).label + (f"_noise_{noise:g}" if noise else "")


@dataclass(frozen=True)
class Tuning:
    """One tuning: ``learners`` on ``task`` at each of ``dofs`` (``[None]``: the task's own),
    those in ``narrow`` searched only around the previous d's choice, with dynamics ``noise``.

    ``budget`` is the roll-outs per run of the selection and the confirmation; ``search_budget``
    those of the search (if smaller, each learner's finalists are run again with ``budget``).
    """

    task: str
    dofs: list[int | None]
    learners: list[str]
    budget: Budget
    search_budget: Budget
    engine: Engine
    narrow: list[int] = field(default_factory=list)
    noise: float = 0.0

    @property
    def across(self) -> list[str]:
        """The learners that get one setting for every d (with several d)."""
        return [n for n in self.learners if n in ACROSS_DOFS and len(self.dofs) > 1]

    def label(self, dof: int | None) -> str:
        """The file label of ``dof`` (:func:`label`)."""
        return label(self.task, dof, self.noise)

    def case(self, dof: int | None) -> str:
        """The settings file's case of ``dof`` (:func:`torchpi2.defaults.case`)."""
        return case(self.task, dof, self.noise)


@dataclass
class Found:
    """What the search found at each d: every setting tried, the settings each learner is
    selected from (its finalists at the full budget, or the settings tried), and its pick,
    ``{d: {learner: ...}}``."""

    tried: dict[int | None, dict[str, list[Outcome]]]
    finals: dict[int | None, dict[str, list[Outcome]]]
    pick: dict[int | None, dict[str, Setting]]


def tune_learners(
    tuning: Tuning, names: list[str], dof: int | None, around: dict[str, Setting] | None = None
) -> tuple[dict[str, list[Outcome]], dict[str, list[Outcome]]]:
    """The learners' search at ``dof``, round by round with all learners in one batch of trials
    per round (narrow for those in ``around``), then each one's finalists at the full budget if
    the search budget is smaller: ({learner: settings tried}, {learner: settings to select
    from})."""
    t = tuning
    tried = search.search_all(
        names, t.task, t.search_budget, dof, engine=t.engine, around=around, noise=t.noise
    )
    if t.search_budget == t.budget:
        return tried, dict(tried)
    finals = {
        name: search.shortlist(
            name, t.task, tried[name], t.budget, dof, engine=t.engine, noise=t.noise
        )
        for name in names
    }
    return tried, finals


def search_dofs(tuning: Tuning) -> Found:
    """Search every learner at every d in turn (at a narrow d around the previous d's choice;
    the one-setting learners only at the d searched in full); pick the per-d learners'
    settings."""
    dofs, across = tuning.dofs, tuning.across
    found = Found({d: {} for d in dofs}, {d: {} for d in dofs}, {d: {} for d in dofs})
    for i, d in enumerate(dofs):
        t0 = time.perf_counter()
        narrow = d in tuning.narrow
        # At a narrow d, a one-setting learner's setting is chosen from the DOFs searched in full.
        names = [name for name in tuning.learners if not (narrow and name in across)]
        around = None
        if narrow:
            before = dofs[i - 1]
            around = {
                name: found.pick[before][name]
                if name in found.pick[before]
                else protocol.select(found.finals[before][name])[0].setting
                for name in names
            }
        found.tried[d], found.finals[d] = tune_learners(tuning, names, d, around)
        for name in names:
            if name not in across:
                found.pick[d][name] = protocol.select(found.finals[d][name])[0].setting
            print(
                f"{tuning.label(d)} {name}: {len(found.tried[d][name])} settings"
                + ("" if name in across else f", chose {found.pick[d][name].describe()}")
            )
        print(f"{tuning.label(d)}: searched, {time.perf_counter() - t0:.0f} s", flush=True)
    return found


def across_dofs(tuning: Tuning, name: str, finals: dict) -> tuple[Setting, list[list[str]]]:
    """One setting of ``name`` for every d: its finalists at every d (each candidate run where it
    was not yet, added to ``finals``), then :func:`search.select_across`; with the table of the
    candidates."""
    dofs = tuning.dofs
    candidates = list(dict.fromkeys(o.setting for d in dofs for o in finals[d].get(name, [])))
    for d in dofs:
        have = {o.setting for o in finals[d].get(name, [])}
        missing = [c for c in candidates if c not in have]
        finals[d][name] = [
            *finals[d].get(name, []),
            *protocol.evaluate_all(
                name,
                tuning.task,
                missing,
                tuning.budget,
                protocol.SEARCH_RUNS,
                protocol.SEARCH_SEED,
                d,
                tuning.engine,
                "across",
                noise=tuning.noise,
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


def choose_across(tuning: Tuning, found: Found) -> dict[str, list[list[str]]]:
    """The one setting for every d of each one-setting learner, into ``found.pick``; the table of
    each one's candidates, ``{learner: rows}``."""
    rows = {}
    for name in tuning.across:
        t0 = time.perf_counter()
        setting, rows[name] = across_dofs(tuning, name, found.finals)
        for d in tuning.dofs:
            found.pick[d][name] = setting
        print(
            f"{name}: one setting for every d, {setting.describe()}, "
            f"{time.perf_counter() - t0:.0f} s",
            flush=True,
        )
    return rows


def confirm(
    tuning: Tuning, found: Found, start: float
) -> tuple[dict[int | None, dict], dict[int | None, dict[str, Outcome]]]:
    """Each pick confirmed on the reporting seeds with its main knob scaled (only ×1 at a narrow
    d), and the anytime criterion's choice beside it: ``({d: {learner: [(scale, outcome)]}},
    {d: {learner: outcome}})``; ``start`` is the tuning's start (``time.perf_counter``)."""
    chosen: dict = {}
    anytime: dict = {}
    for d in tuning.dofs:
        scales = (1.0,) if d in tuning.narrow else protocol.SCALES
        chosen[d] = search.robustness_all(
            {name: found.pick[d][name] for name in tuning.learners},
            tuning.task,
            tuning.budget,
            d,
            engine=tuning.engine,
            scales=scales,
            noise=tuning.noise,
        )
        anytime[d] = confirm_anytime(tuning, d, found.finals[d], chosen[d])
        print(f"{tuning.label(d)}: confirmed, {time.perf_counter() - start:.0f} s", flush=True)
    return chosen, anytime


def confirm_anytime(
    tuning: Tuning, dof: int | None, finals: dict[str, list[Outcome]], chosen: dict
) -> dict[str, Outcome]:
    """Each learner's best setting by the anytime score among the settings it was selected from
    (``finals``), confirmed on the reporting seeds where it differs from the final-cost choice
    (whose confirmation ``chosen`` holds)."""
    out: dict[str, Outcome] = {}
    jobs = []
    for name in tuning.learners:
        confirmed = dict(chosen[name])[1.0]
        pick = protocol.select(finals[name])[1].setting if finals.get(name) else confirmed.setting
        if pick == confirmed.setting:
            out[name] = confirmed
        else:
            jobs.append((name, pick))
    outcomes = protocol.evaluate_jobs(
        jobs,
        tuning.task,
        tuning.budget,
        protocol.CONFIRM_RUNS,
        protocol.CONFIRM_SEED,
        dof,
        tuning.engine,
        "anytime",
        noise=tuning.noise,
    )
    out.update({name: o for (name, _), o in zip(jobs, outcomes, strict=True)})
    return {name: out[name] for name in tuning.learners}
