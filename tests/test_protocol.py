"""The comparison protocol: budget, grids, selection rule, and the tuned table reaching train.py."""

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from torchpi2 import protocol, search
from torchpi2.defaults import table, tuned
from torchpi2.jobs import TrainConfig, build, fill_defaults
from torchpi2.learners import gradient, power, sampling
from torchpi2.protocol import Budget, Outcome, Setting
from torchpi2.study import tuning
from torchpi2.study.spec import TaskSpec


def test_budget_gives_reusing_settings_more_updates_for_the_same_rollouts():
    budget = Budget(1500, 15)
    assert [budget.updates(k) for k in (0, 5, 7)] == [100, 149, 186]
    for k in (0, 5, 7):  # K at first, then K - k per update: never over the budget
        assert 15 + (budget.updates(k) - 1) * (15 - k) <= 1500
    assert protocol.budget_for("viapoint") == Budget(1500, 15)
    assert protocol.budget_for("reach", 2) == Budget(3000, 2)


def test_grid_offers_every_learner_its_knobs():
    pi2 = protocol.grid("pi2", 15)
    assert {s.reuse for s in pi2} == {0, 5, 7} and {s.anneal for s in pi2} == {False, True}
    noises = sorted({s.noise_std for s in pi2})
    assert noises[-1] / noises[0] >= 1000  # three decades
    assert {s.learning_rate for s in pi2} == {None}
    enac = protocol.grid("enac", 15)
    assert {s.reuse for s in enac} == {0}  # on-policy: no reuse
    assert {s.temperature for s in protocol.grid("power", 15)} == set(power.TEMPERATURES)
    refined = protocol.refine("enac", Setting(1.0, 0.01))
    rates = sorted({s.learning_rate for s in refined})
    assert max(b / a for a, b in itertools.pairwise(rates)) == pytest.approx(2.0)
    assert protocol.refine("pi2", Setting(10.0)) == []
    with pytest.raises(ValueError, match="does not explore"):
        protocol.grid("backprop", 15)


def test_edges_are_found_and_extended():
    assert protocol.on_edge(1.0, [1.0, 2.0, 5.0]) == -1
    assert protocol.on_edge(5.0, [1.0, 2.0, 5.0]) == 1
    assert protocol.on_edge(2.0, [1.0, 2.0, 5.0]) == 0
    more = protocol.extend(Setting(5.0), "noise_std", [1.0, 2.0, 5.0])
    assert [s.noise_std for s in more] == pytest.approx([12.5, 31.25])
    assert protocol.extend(Setting(2.0), "noise_std", [1.0, 2.0, 5.0]) == []


def outcome(costs, failure=None):
    costs = np.asarray(costs, dtype=float)
    return Outcome(Setting(1.0), np.arange(len(costs)) * 10, costs, failure, 0.0)


def test_both_criteria_and_stability():
    fast = outcome([[100.0, 100.0], [0.5, 1.5], [0.4, 0.4]])
    assert fast.mean_rollouts_to(10) == 10 and fast.mean_rollouts_to(100) == 10 and fast.stable
    slow = outcome([[100.0], [50.0], [0.01]])
    assert slow.mean_rollouts_to(100) == 20 and slow.final == pytest.approx(0.01)
    assert protocol.select([fast, slow]) == (slow, fast)  # the two criteria disagree
    worse = outcome([[100.0, 100.0], [1.0, 200.0]])
    assert not worse.stable and worse.final == np.inf and worse.cells()[-1].startswith("unstable")
    assert not outcome([[100.0], [1.0]], failure="nan").stable


def test_one_setting_across_cases_is_the_closest_to_each_best_on_geometric_average():
    def at(noise, final):
        costs = [[100.0], [final]] if np.isfinite(final) else [[100.0], [np.nan]]
        return Outcome(Setting(noise), np.array([0, 10]), np.asarray(costs), None, 0.0)

    # σ 10 is best at d = 2, σ 50 at d = 50; σ 20 is best at neither but closest to both:
    # final ÷ best 1 · 1.5 for σ 10, 1.1 · 1.1 for σ 20, 4 · 1 for σ 50.
    cases = {
        2: [at(10.0, 1.0), at(20.0, 1.1), at(50.0, 4.0)],
        50: [at(10.0, 3.0), at(20.0, 2.2), at(50.0, 2.0)],
    }
    assert search.select_across(cases) == Setting(20.0)
    # Stable in every case comes first: σ 20 diverging at one d loses to the stable σ 10.
    cases[50][1] = at(20.0, np.nan)
    assert search.select_across(cases) == Setting(10.0)
    # A setting not tried in every case is not a candidate.
    assert search.select_across({2: [at(1.0, 0.1), *cases[2]], 50: cases[50]}) == Setting(10.0)
    with pytest.raises(ValueError, match="no setting was tried in every case"):
        search.select_across({2: [at(1.0, 0.1)], 50: [at(2.0, 0.1)]})


def test_finalists_are_the_best_of_the_search_rerun_with_the_full_budget():
    tried = protocol.evaluate_all(
        "pi2", "viapoint", [Setting(n) for n in (1e-3, 30.0, 60.0)], Budget(60, 15), 2, 1000
    )
    finals = search.shortlist("pi2", "viapoint", tried, Budget(150, 15), finalists=2, runs=2)
    ranked = sorted((o for o in tried if o.stable), key=lambda o: o.final)
    assert [o.setting for o in finals] == [o.setting for o in ranked[:2]]
    assert Setting(1e-3) not in [o.setting for o in finals]  # too little noise to move θ
    assert all(o.total_rollouts[-1] == 150 and o.costs.shape == (11, 2) for o in finals)


def test_a_narrow_search_starts_from_the_given_setting():
    start = Setting(1.0, 0.01)
    tried = search.search_all(
        ["reinforce"],
        "viapoint",
        Budget(30, 15),
        runs=1,
        max_extensions=0,
        around={"reinforce": start},
    )["reinforce"]
    assert {o.setting for o in tried} == {start, *protocol.refine("reinforce", start)}


def test_viapoint_protocol_on_a_tiny_grid_picks_the_known_winner(monkeypatch):
    """σ = 1e-3 cannot move θ by the hundreds the via-point needs within 10 updates; σ = 30 can,
    and annealing or reuse cannot make 1e-3 win. The protocol must pick σ = 30 by both criteria."""
    monkeypatch.setattr(sampling, "NOISES", (1e-3, 30.0))
    budget = Budget(150, 15)
    tried = search.search_all(["pi2"], "viapoint", budget, runs=3, max_extensions=0)["pi2"]
    assert len(tried) == 2 * 2 * 3  # noise × anneal × reuse
    by_final, by_speed = protocol.select(tried)
    assert by_final.setting.noise_std == 30.0 and by_speed.setting.noise_std == 30.0
    small = [o for o in tried if o.setting.noise_std == 1e-3]
    assert all(o.mean_rollouts_to(10) is None for o in small)
    assert by_final.final < 0.1 * min(o.final for o in small)
    curve = search.robustness_all({"pi2": by_final.setting}, "viapoint", budget, runs=2)["pi2"]
    assert [s for s, _ in curve] == list(protocol.SCALES)
    assert dict(curve)[1.0].setting == by_final.setting


def test_tuned_anneal_reuse_and_updates_reach_the_job():
    row = tuned("pi2", "viapoint")
    filled = fill_defaults(TrainConfig())
    assert filled.anneal == row.get("anneal", False)
    assert filled.reuse == row.get("reuse", 0)
    assert filled.updates == row.get("updates", 100)
    assert filled.noise_std == row["noise_std"]
    assert fill_defaults(TrainConfig(anneal=False)).anneal is False
    assert fill_defaults(TrainConfig(reuse=0, updates=7)).reuse == 0
    job = build(TrainConfig(runs=1))
    assert job.learner.anneal_updates == (filled.updates if filled.anneal else None)
    assert job.learner.reuse == filled.reuse
    assert protocol.tuned_setting("pi2", "viapoint").reuse == filled.reuse


def test_tuned_anneal_and_reuse_reach_train_py(tmp_path, train_cli):
    row = tuned("pi2", "viapoint")
    result = train_cli("--updates", "3", "--logdir", str(tmp_path), "--no-progress")
    assert result.returncode == 0, result.stderr
    (summary,) = tmp_path.glob("*/summary.json")
    config = json.loads(summary.read_text())["config"]
    assert (config["anneal"], config["reuse"]) == (row.get("anneal", False), row.get("reuse", 0))
    result = train_cli("--updates", "3", "--no-anneal", "--logdir", str(tmp_path / "b"))
    assert result.returncode == 0, result.stderr
    (summary,) = (tmp_path / "b").glob("*/summary.json")
    assert json.loads(summary.read_text())["config"]["anneal"] is False


def test_pi2_default_viapoint_cuts_the_cost_100x_within_the_measured_budget():
    """PI² with the default via-point settings (the tuned row: σ 10 annealed, 7 of 15 reused),
    5 runs per seed: the mean cost is 100× below the start within 700 roll-outs per run
    (measured 599, 591 and 583 on seeds 0-2) and ends below 1 (measured 0.02-0.08)."""
    for seed in (0, 1):
        job = build(TrainConfig(runs=5, seed=seed))
        history = job.learn()
        costs = history.costs.cpu().numpy()
        hit = protocol.Outcome(
            protocol.tuned_setting("pi2", "viapoint"),
            np.asarray(history.total_rollouts),
            costs,
            history.failure,
            0.0,
        )
        assert hit.stable
        assert hit.mean_rollouts_to(100) is not None and hit.mean_rollouts_to(100) <= 700
        assert hit.final < 1.0
        assert history.total_rollouts[-1] <= protocol.budget_for("viapoint").total_rollouts


def test_all_learners_round_by_round_try_what_each_would_alone(monkeypatch):
    """search_all runs each round of every learner as one batch (one Ray experiment); the
    settings, their order and their outcomes are those of one learner after the other."""
    monkeypatch.setattr(sampling, "NOISES", (1e-3, 30.0))
    monkeypatch.setattr(gradient, "NOISES", (0.1, 1.0))
    monkeypatch.setattr(gradient, "COARSE_RATES", (1e-2, 1.0))
    monkeypatch.setattr(gradient, "REFINE_STEPS", (0.5, 1.0))
    budget = Budget(45, 15)
    learners = ["pi2", "enac"]
    together = search.search_all(learners, "viapoint", budget, runs=2, max_extensions=1)
    for name in learners:
        alone = search.search_all([name], "viapoint", budget, runs=2, max_extensions=1)[name]
        assert [o.setting for o in together[name]] == [o.setting for o in alone]
        assert [o.cells() for o in together[name]] == [o.cells() for o in alone]
    chosen = {name: protocol.select(together[name])[0].setting for name in learners}
    curves = search.robustness_all(chosen, "viapoint", budget, runs=2)
    alone = search.robustness_all({"enac": chosen["enac"]}, "viapoint", budget, runs=2)["enac"]
    assert [(s, o.cells()) for s, o in curves["enac"]] == [(s, o.cells()) for s, o in alone]
    assert [
        o.setting.noise_std / chosen["pi2"].noise_std for _, o in curves["pi2"]
    ] == pytest.approx(protocol.SCALES)


def chosen_rows(path: Path) -> dict[str, str]:
    """learner → setting of the "Chosen settings" table of a protocol report."""
    text = path.read_text().split("## Chosen settings", 1)[1].split("\n## ", 1)[0]
    rows = [line.split("|")[1:3] for line in text.splitlines() if line.startswith("| ")]
    return {name.strip(): setting.strip() for name, setting in rows[1:]}


def test_the_settings_file_is_what_the_protocol_reports_chose():
    """Every tuned row of ``torchpi2/settings.json`` is the setting its protocol report chose."""
    results = Path(__file__).resolve().parents[1] / "experiments" / "results"
    checked = 0
    for key, rows in table().items():
        spec, _, noise = key.partition(" noise ")
        task = TaskSpec.parse(spec)
        label = tuning.label(task.name, task.dof, float(noise or 0))
        report = results / f"protocol_{label}.md"
        chosen = chosen_rows(report)
        for learner, criteria in rows.items():
            if learner in chosen:
                assert protocol.setting_of(criteria["final"]).describe() == chosen[learner], (
                    f"{key} {learner}: settings.json and {report.name} disagree"
                )
                checked += 1
    assert checked >= 20
