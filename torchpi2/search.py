"""The protocol's search rounds: each learner's grid, refinement and edge extensions
(:func:`search_all`), the finalists of a smaller-budget search (:func:`shortlist`),
one setting across cases (:func:`select_across`) and the robustness curves (:func:`robustness_all`).

The settings, budget, measures and selection rule are :mod:`torchpi2.protocol`'s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from torchpi2.learners import LEARNERS
from torchpi2.protocol import (
    CONFIRM_RUNS,
    CONFIRM_SEED,
    FINALISTS,
    SCALES,
    SEARCH_RUNS,
    SEARCH_SEED,
    Budget,
    Outcome,
    Setting,
    evaluate_all,
    evaluate_jobs,
    extend,
    grid,
    main_parameter,
    refine,
    select,
)
from torchpi2.sweep import LOCAL, Engine


def search_all(
    learners: Sequence[str],
    task: str,
    budget: Budget,
    dof: int | None = None,
    runs: int = SEARCH_RUNS,
    seed: int = SEARCH_SEED,
    max_extensions: int = 3,
    engine: Engine = LOCAL,
    around: dict[str, Setting] | None = None,
    *,
    noise: float = 0.0,
) -> dict[str, list[Outcome]]:
    """Every setting the protocol tries for each learner: the grid, the gradient learners'
    refinement, then edge extensions of the winner (at most ``max_extensions`` rounds), round by
    round: each round (the grids, the refinements, each extension) is one batch of trials of all
    learners on ``engine``. The trials are the same as one learner after the other, so are the
    outcomes (a single learner is ``search_all([name], ...)[name]``).

    ``around``: a learner in it skips the grid and starts from its setting there (e.g. the
    choice at fewer DOFs), its refinement and edge extensions only: a narrower search, for where
    the grid does not fit."""
    around = around or {}
    results: dict[str, dict[Setting, Outcome]] = {name: {} for name in learners}
    prefix = learners[0] if len(learners) == 1 else "all"

    def run(new: dict[str, list[Setting]], label: str) -> None:
        jobs = [
            (name, s)
            for name, settings in new.items()
            for s in dict.fromkeys(settings)
            if s not in results[name]
        ]
        outcomes = evaluate_jobs(
            jobs, task, budget, runs, seed, dof, engine, f"{prefix}-{label}", noise=noise
        )
        for (name, s), outcome in zip(jobs, outcomes, strict=True):
            results[name][s] = outcome

    def best(name: str) -> Setting:
        return select(list(results[name].values()))[0].setting

    def picks(name: str) -> list[Setting]:  # both criteria's winners
        return list(dict.fromkeys(o.setting for o in select(list(results[name].values()))))

    first = {
        name: [around[name]] if name in around else grid(name, budget.per_update)
        for name in learners
    }
    run(first, "start" if all(name in around for name in learners) else "grid")
    run({name: refine(name, best(name)) for name in learners}, "refine")
    for round_ in range(max_extensions):
        new = {
            name: [s for pick in picks(name) for s in _extensions(name, pick, results[name])]
            for name in learners
        }
        if not any(new.values()):
            break
        run(new, f"extend{round_}")
    return {name: list(outcomes.values()) for name, outcomes in results.items()}


def _extensions(learner: str, best: Setting, tried: dict[Setting, Outcome]) -> list[Setting]:
    """The settings not yet in ``tried`` that extend the grid past the edges ``best`` is on:
    its learner's :attr:`~torchpi2.learners.Learner.knobs`' (a gradient learner's learning rate
    and noise std, another's noise std)."""
    return [
        s
        for name in LEARNERS[learner].knobs
        for s in extend(best, name, [getattr(x, name) for x in tried])
        if s not in tried
    ]


def shortlist(
    learner: str,
    task: str,
    tried: Sequence[Outcome],
    budget: Budget,
    dof: int | None = None,
    finalists: int = FINALISTS,
    runs: int = SEARCH_RUNS,
    seed: int = SEARCH_SEED,
    engine: Engine = LOCAL,
    *,
    noise: float = 0.0,
) -> list[Outcome]:
    """The ``finalists`` best of ``tried`` (lowest mean final cost among stable settings, from a
    search with a smaller budget) run again with the full ``budget``, the search's runs and seed;
    the selection rule then picks among these."""
    stable = sorted((o for o in tried if o.stable), key=lambda o: o.final)
    best = [o.setting for o in stable[:finalists]] or [min(tried, key=Outcome.speed).setting]
    return evaluate_all(
        learner, task, best, budget, runs, seed, dof, engine, "finalists", noise=noise
    )


def gaps_across(outcomes: dict[Any, Sequence[Outcome]]) -> dict[Setting, list[float]]:
    """For each setting tried in every case (e.g. every d of the arm), its mean final cost ÷ the
    best of those settings' in each case, one ratio per case (not finite where it is unstable).

    Raises:
        ValueError: no setting was tried in every case.
    """
    finals = [{o.setting: o.final for o in tried} for tried in outcomes.values()]
    common = [s for s in finals[0] if all(s in f for f in finals)]
    if not common:
        raise ValueError("no setting was tried in every case")
    best = [min(f[s] for s in common) for f in finals]
    return {s: [f[s] / b for f, b in zip(finals, best, strict=True)] for s in common}


def select_across(outcomes: dict[Any, Sequence[Outcome]]) -> Setting:
    """One setting for every case, among the settings tried in every case (:func:`gaps_across`):
    the one stable in the most cases, then with the lowest sum over cases of log10(final / the
    best final of that case), i.e. the closest on geometric average to each case's best.

    Raises:
        ValueError: no setting was tried in every case.
    """
    gaps = gaps_across(outcomes)

    def rank(setting: Setting) -> tuple[int, float]:
        ratios = gaps[setting]
        unstable = sum(not math.isfinite(r) for r in ratios)
        return unstable, sum(math.log10(r) for r in ratios if math.isfinite(r))

    return min(gaps, key=rank)


def robustness_all(
    settings: dict[str, Setting],
    task: str,
    budget: Budget,
    dof: int | None = None,
    runs: int = CONFIRM_RUNS,
    seed: int = CONFIRM_SEED,
    engine: Engine = LOCAL,
    scales: Sequence[float] = SCALES,
    *,
    noise: float = 0.0,
) -> dict[str, list[tuple[float, Outcome]]]:
    """Both criteria with the main hyper-parameter of each learner's chosen setting
    (``{learner: setting}``) scaled by ``scales`` (the 1× point is the confirmation of the chosen
    setting), all of them one batch of trials on ``engine``."""
    jobs = [
        (learner, replace(s, **{main_parameter(learner): getattr(s, main_parameter(learner)) * k}))
        for learner, s in settings.items()
        for k in scales
    ]
    prefix = next(iter(settings)) if len(settings) == 1 else "all"
    outcomes = evaluate_jobs(
        jobs, task, budget, runs, seed, dof, engine, f"{prefix}-robustness", noise=noise
    )
    n = len(scales)
    return {
        learner: list(zip(scales, outcomes[i * n : (i + 1) * n], strict=True))
        for i, learner in enumerate(settings)
    }
