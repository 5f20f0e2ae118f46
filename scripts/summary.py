"""The README's results summary, generated from the results files the experiments wrote.

    python scripts/summary.py          # rewrite the table between the README's summary markers
    python scripts/summary.py --check  # exit 1 if the README's table is not what the files give

Each row reads one results file under ``experiments/results/`` (the JSON of ``compare.py``,
``arm_table.py`` and ``dog_jump.py``) and compares PI² with the paper's claim: the final cost
(every learner's final-cost setting) and the roll-outs to 10× below the start (every learner's
faster setting of the two criteria) against the best / fastest of the paper's gradient
learners, each a mean over runs with its 95 % bootstrap interval (:mod:`torchpi2.stats`). A
verdict ("lower", "faster", "met") is written only where the intervals separate, else "within
noise"; the reproduced column is "yes" where every part of the claim holds, "partly" where some
does, "no" where none does.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from torchpi2.learners import GRADIENT
from torchpi2.report import interval_cell
from torchpi2.study.claims import against_gradient, outcome

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "experiments" / "results"
README = ROOT / "README.md"
START, END = "<!-- summary:start -->", "<!-- summary:end -->"
WALL = ("<!-- wall:start -->", "<!-- wall:end -->")


def tables(path: Path) -> list[list[dict[str, str]]]:
    """Every Markdown table of a file, as rows of ``{header: cell}``."""
    found, block = [], []
    for line in [*path.read_text().splitlines(), ""]:
        if line.startswith("|"):
            block.append([c.strip() for c in line.strip().strip("|").split("|")])
            continue
        if len(block) > 2:
            found.append([dict(zip(block[0], row, strict=True)) for row in block[2:]])
        block = []
    return found


def figure_row(name: str, title: str, anchor: str) -> list[str] | None:
    """A Figure 1c/1d/2 row from ``compare.py``'s JSON (``None`` if the file is missing)."""
    path = RESULTS / f"{name}.json"
    if not path.exists():
        return None
    data = json.loads(path.read_text())
    lower, faster, finals, speed = against_gradient(data["results"])
    runs = data["meta"]["runs"]
    ours = f"{finals}; {speed} ({runs} runs)"
    return [
        title,
        data["meta"]["claim"],
        ours,
        outcome([lower == "lower", faster == "faster"]),
        anchor,
    ]


def arm_row(
    name: str = "arm_table", title: str = "Section 5.3 table, Figure 3: 2/10/50-DOF arm"
) -> list[str] | None:
    """Section 5.3: PI² against the paper's gradient learners at every d of ``arm_table.py``."""
    path = RESULTS / f"{name}.json"
    if not path.exists():
        return None
    data = json.loads(path.read_text())
    lower, faster, ratios = [], [], []
    for d, numbers in data["results"].items():
        low, fast, _, _ = against_gradient(numbers)
        lower.append(low == "lower")
        faster.append(fast == "faster")
        best = min((k for k in numbers if k in GRADIENT), key=lambda k: numbers[k]["final"][0])
        ratios.append((d, numbers[best]["final"][0] / numbers["pi2"]["final"][0]))
    shown = ", ".join(f"{r:.2f}× at {d}" for d, r in ratios)
    ours = (
        f"PI² lower than the best gradient learner beyond noise at {sum(lower)} of {len(lower)} "
        f"d (its mean final cost below by {shown} DOFs); faster to 10× lower at {sum(faster)} of "
        f"{len(faster)} d ({data['meta']['runs']} runs)"
    )
    paper = (
        "PI² lowest at every d, its lead growing to 7–10× at 50 DOFs; an order of magnitude faster"
    )
    grows = bool(ratios) and ratios[-1][0] == "50" and ratios[-1][1] >= 7
    parts = [all(lower), all(faster)] + ([grows] if any(d == "50" for d, _ in ratios) else [])
    return [title, paper, ours, outcome(parts), "section-53-the-multi-dof-arm"]


def dog_row() -> list[str]:
    """Section 5.4: the forward progress PI² adds to the seed jump (``dog_jump.py``)."""
    data = json.loads((RESULTS / "dog" / "results.json").read_text())
    gain = data["distance_gain_cm"]
    improves, met = gain[1] > 0, gain[1] >= 15
    ours = (
        f"{interval_cell(gain, 2)} cm more forward progress after 100 trials ({data['runs']} runs)"
    )
    return [
        "Section 5.4, Figures 4b, 5: robot dog jumping a gap",
        "about 15 cm more forward progress",
        ours,
        outcome([improves, met]),
        "../tasks/dog.md",
    ]


def summary(link: str) -> str:
    """The summary table; ``link`` is the path of the results page from where it is shown."""
    rows = [
        figure_row("figure_1c", "Figure 1c: reach, 15 roll-outs per update", "figure-1c"),
        figure_row("figure_1d", "Figure 1d: reach, 2 roll-outs per update", "figure-1d"),
        figure_row("figure_2", "Figure 2: via-point, 15 roll-outs per update", "figure-2"),
        arm_row(),
        dog_row(),
        figure_row(
            "figure_2_noise_0.1", "Figure 2 with dynamics noise S = 0.1 (not in the paper)", "noise"
        ),
        figure_row("figure_2_noise_1", "Figure 2 with dynamics noise S = 1", "noise"),
        arm_row("arm_table_noise_0.1", "10-DOF arm with dynamics noise S = 0.1"),
        arm_row("arm_table_noise_1", "10-DOF arm with dynamics noise S = 1"),
    ]
    rows = [r for r in rows if r is not None]
    lines = [
        "| experiment | paper | ours (mean [95 % interval]) | reproduced | details |",
        "|---|---|---|---|---|",
    ]
    for title, paper, ours, reproduced, anchor in rows:
        if anchor == "noise":
            target = link.replace("results.md", "noise.md")
        elif anchor.startswith(".."):
            target = link.replace("results.md", anchor[3:])
        else:
            target = f"{link}#{anchor}"
        lines.append(f"| {title} | {paper} | {ours} | **{reproduced}** | [results]({target}) |")
    return "\n".join(lines)


def wall_time() -> str:
    """The quick start's time, from the benchmark's table of the default job as a whole command."""
    path = RESULTS / "benchmark_wall.md"
    (row,) = tables(path)[0]
    load = re.search(r"load average ([\d.]+)", path.read_text()).group(1)
    wall, torch_s, learn = (
        row[k] for k in ("`python train.py` wall, s", "`import torch`, s", "learning, s")
    )
    return (
        f"It took {wall} s wall on a 2-core machine at a load of {load} ({torch_s} s of it "
        f"importing torch, {learn} s learning; `scripts/benchmark.py`, [Benchmarks]"
        "(docs/benchmarks.md))."
    )


def replace(text: str, markers: tuple[str, str], body: str) -> str:
    """``text`` with what stands between the two markers replaced by ``body``."""
    start, end = markers
    if start not in text or end not in text:
        raise SystemExit(f"error: README.md has no {start} … {end} markers")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{start}\n{body}\n{end}{tail}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check the README's table")
    args = parser.parse_args(argv)
    text = README.read_text()
    new = replace(text, (START, END), summary("docs/results.md"))
    new = replace(new, WALL, wall_time())
    if args.check:
        if new != text:
            print(
                "error: README.md's summary is stale; run python scripts/summary.py",
                file=sys.stderr,
            )
            return 1
        return 0
    README.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
