"""PI² against the paper's gradient learners: the verdicts of the README's results summary
(``scripts/summary.py``), from the measures the experiments write (``compare.py``'s and
``arm_table.py``'s JSON, :func:`torchpi2.stats.summarise`)."""

from __future__ import annotations

from torchpi2.learners import GRADIENT
from torchpi2.report import interval_cell
from torchpi2.stats import from_json, verdict


def outcome(parts: list[bool]) -> str:
    """ "yes" where every part of a claim holds, "partly" where some do, "no" where none does."""
    return "yes" if all(parts) else "partly" if any(parts) else "no"


def against_gradient(numbers: dict) -> tuple[str, str, str, str]:
    """PI² against the paper's gradient learners, each with its own setting of each criterion:
    (lower?, faster?, the final costs compared, the roll-outs to 10× compared). The final cost
    is each learner's final-cost setting's; the speed each learner's faster setting's of the
    two criteria."""

    def fast(name: str) -> dict:
        """The learner's faster setting to 10× of the two criteria's, among those whose every
        run got there (its final-cost one if neither)."""
        rows = [numbers[k] for k in (name, f"{name} (anytime)") if k in numbers]
        every = [r for r in rows if r["reached_10"] == r["runs"]]
        return min(every, key=lambda r: r["to_10"][0]) if every else numbers[name]

    gradient = [k for k in numbers if k in GRADIENT]
    best = min(gradient, key=lambda k: numbers[k]["final"][0])
    every = [k for k in gradient if fast(k)["reached_10"] == fast(k)["runs"]]
    fastest = min(every or gradient, key=lambda k: fast(k)["to_10"][0])
    pi2, pi2_fast, their_fast = numbers["pi2"], fast("pi2"), fast(fastest)
    lower = verdict(from_json(pi2["final"]), from_json(numbers[best]["final"]))
    faster = verdict(
        from_json(pi2_fast["to_10"]), from_json(their_fast["to_10"]), "faster", "slower"
    )
    if pi2_fast["reached_10"] < pi2_fast["runs"]:
        every_run = their_fast["reached_10"] == their_fast["runs"]
        faster = "slower" if every_run else "within noise"
    theirs = interval_cell(numbers[best]["final"])
    finals = f"final cost PI² {interval_cell(pi2['final'])} vs {best} {theirs}: {lower}"
    speed = (
        f"10× lower (faster settings) after {interval_cell(pi2_fast['to_10'])} vs {fastest}'s "
        f"{interval_cell(their_fast['to_10'])} roll-outs: {faster}"
    )
    return lower, faster, finals, speed
