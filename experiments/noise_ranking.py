"""Which learners keep their ranking under dynamics noise (no learning: reads the results).

    python experiments/noise_ranking.py

Reads the via-point (``figure_2*.json``, ``compare.py``) and 10-DOF arm (``arm_table*.json``,
``arm_table.py``) results without and with dynamics noise S (``--dynamics-noise``) and writes
``experiments/results/noise_ranking.md``: per case and S every learner's final-cost setting
ranked by its mean final cost (with its final cost ÷ PI²'s) and by its mean anytime score, each
with the verdict against PI² from the 95 % intervals ("lower", "higher" or "within noise"); and
whether PI²'s lead over the best gradient learner grows, holds or vanishes as S grows: the best
gradient learner's mean final cost ÷ PI²'s with its 95 % bootstrap interval at each S; "grows"
/ "shrinks" where the interval at the largest S lies wholly above / below the noiseless one,
"vanishes" where it then contains 1, "reverses" where it lies below 1, else "holds"
(:func:`trend`, which also words the case of a PI² that trails without noise).
"""

from __future__ import annotations

import json
from pathlib import Path

from torchpi2.learners import GRADIENT
from torchpi2.report import markdown_table
from torchpi2.stats import Interval, from_json, ratio_interval, verdict

RESULTS = Path(__file__).parent / "results"
CASES = {
    "via-point (Figure 2)": ("figure_2", None),
    "10-DOF arm (Section 5.3)": ("arm_table", "10"),
}


def load(stem: str, dof: str | None) -> dict[float, dict]:
    """{S: {learner: measures}} of every file of ``stem`` (S = 0 the noiseless one)."""
    out = {}
    for path in sorted(RESULTS.glob(f"{stem}*.json")):
        if path.stem != stem and not path.stem.startswith(f"{stem}_noise_"):
            continue
        data = json.loads(path.read_text())
        numbers = data["results"] if dof is None else data["results"].get(dof)
        if numbers is not None:
            out[float(data["meta"].get("dynamics_noise", 0.0))] = numbers
    return dict(sorted(out.items()))


def lead(numbers: dict) -> tuple[str, Interval]:
    """The best gradient learner and its mean final cost ÷ PI²'s, with the interval."""
    best = min((k for k in numbers if k in GRADIENT), key=lambda k: numbers[k]["final"][0])
    return best, ratio_interval(numbers[best]["final_runs"], numbers["pi2"]["final_runs"])


def floor(noise: float) -> str:
    """The via-point cost no open-loop θ can go below at dynamics noise S: 1e8 Var(y_300ms),
    from the DMP's linear response to the Brownian increments, and the std of y_300ms."""
    from torchpi2.tasks import ViaPoint

    task = ViaPoint()
    d = task.dmp
    var = float((noise * d.noise_scale) ** 2 * d._resp_y[task.via_index].square().sum())
    return f"S = {noise:g}: std of y_300ms {var**0.5:.3g}, cost floor {task.via_weight * var:.3g}"


def trend(first: Interval, last: Interval) -> str:
    """What happens to PI²'s lead (the best gradient learner's final cost ÷ PI²'s, above 1 where
    PI² ends lower) between two noise levels, from the ratio's intervals."""
    change = {1: "by more", -1: "by less", 0: "by as much (the intervals overlap)"}
    if first.low > 1:
        if last.high < 1:
            return "PI²'s lead reverses (it ends higher beyond noise)"
        if last.low <= 1:
            return "PI²'s lead vanishes (within noise)"
        return {1: "PI²'s lead grows", -1: "PI²'s lead shrinks", 0: "PI²'s lead holds"}[
            last.compare(first)
        ]
    if first.high < 1:
        if last.low > 1:
            return "PI² trails without noise and leads with it"
        if last.high >= 1:
            return "PI² trails without noise; with it the gap vanishes (within noise)"
        return "PI² trails " + change[-last.compare(first)]
    return "within noise without noise; " + (
        "PI² leads with it"
        if last.low > 1
        else "PI² trails with it"
        if last.high < 1
        else "within noise with it"
    )


def main() -> None:
    lines = [
        "Final-cost settings only; ranks by the mean final cost and by the mean anytime score over "
        "runs (lower is better for both); the verdict against PI² from the 95 % bootstrap "
        "intervals of the two means. `python "
        "experiments/noise_ranking.py` from the files of `compare.py` and `arm_table.py`.",
        "",
    ]
    for title, (stem, dof) in CASES.items():
        by_noise = load(stem, dof)
        if not by_noise:
            continue
        if stem == "figure_2":
            lines += [
                "The via-point's expected cost has a floor no open-loop movement can go below, "
                "1e8 Var(y_300ms): " + "; ".join(floor(s) for s in by_noise if s) + ".",
                "",
            ]
        names = [k for k in next(iter(by_noise.values())) if "(" not in k]
        rows = []
        for name in names:
            cells = [name]
            for numbers in by_noise.values():
                v, pi2 = numbers[name], numbers["pi2"]
                for measure in ("final", "anytime"):
                    order = sorted(
                        (k for k in numbers if "(" not in k), key=lambda k: numbers[k][measure][0]
                    )
                    side = (
                        "—"
                        if name == "pi2"
                        else verdict(from_json(v[measure]), from_json(pi2[measure]))
                    )
                    value = (
                        f"{v['final'][0] / pi2['final'][0]:.3g}×"
                        if measure == "final"
                        else f"{v['anytime'][0]:.2f}"
                    )
                    cells.append(f"{order.index(name) + 1} ({value}, {side})")
            rows.append(cells)
        leads = {s: lead(n) for s, n in by_noise.items()}
        ratios = [f"S = {s:g}: {b} at {r}× PI²'s" for s, (b, r) in leads.items()]
        first, last = leads[min(leads)][1], leads[max(leads)][1]
        word = trend(first, last) if len(leads) > 1 else "—"
        lines += [
            f"### {title}",
            "",
            *markdown_table(
                [
                    "learner",
                    *(
                        head
                        for s in by_noise
                        for head in (
                            f"S = {s:g}: final-cost rank (÷ PI², vs PI²)",
                            f"S = {s:g}: anytime rank (score, vs PI²)",
                        )
                    ),
                ],
                rows,
            ),
            "",
            f"The best gradient learner's mean final cost ÷ PI²'s [95 % interval]: "
            f"{'; '.join(ratios)}. From the noiseless task to the noisiest: **{word}**.",
            "",
        ]
    (RESULTS / "noise_ranking.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
