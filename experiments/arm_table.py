"""Reproduce the multi-DOF via-point comparison of Section 5.3: its table and Figure 3.

    python experiments/arm_table.py                   # d = 2, 10, 50; 30 runs × 1000 updates
    python experiments/arm_table.py --dofs 2 10 --budget 4500
    python experiments/arm_table.py --dofs 10 --dynamics-noise 1   # the stochastic arm

PI², REINFORCE, GPOMDP (the paper's "PG") and eNAC ("NAC"), and beside them the learners that adapt
their own exploration (PI²-CMA, PI^BB, CMA-ES, not in the paper), learn the planar d-DOF arm of
``torchpi2.tasks.Arm`` (eq. 39) with 15 roll-outs per update under the comparison protocol of
``torchpi2/protocol.py`` (the same roll-out budget for every learner, 15 000 per run by default),
each learner as one batch of ``--runs`` seeded runs (30), with both selection criteria's
settings (the anytime one where it differs, rows "(anytime)"). PI² has one setting for every d
(no learning rate); the gradient learners use their per-d rows, as the paper re-tuned their
learning rates for every example (both in ``torchpi2/settings.json``, from ``python
experiments/tune.py --task arm --dof 2 10 50 --budget 3000 --narrow 50``).

Writes to ``experiments/results/``:

- ``arm_table.md`` (``arm_table_noise_{S}.md`` with noise): final cost mean ± std per algorithm
  and d beside the paper's, the ratios between learners (ours and the paper's), and per d every
  measure with its 95 % interval (:mod:`torchpi2.report`), the settings and the wall time;
  ``arm_table.json``, the same numbers;
- ``arm_{d}_curves.png`` (Figure 3a,c,e: mean noiseless cost with its 95 % band against
  roll-outs, log x-axis), ``_log.png`` (log cost), ``_updates.png`` (against updates),
  ``_profile.png`` (the performance profile of the final costs);
- ``arm_{d}_paths.png`` (Figure 3b,d,f: end-effector paths of run 0 of every learner and the
  initial one, the via-point G, a stroboscopic sketch of the arm along PI²'s path);
- TensorBoard logs under ``results/tb/arm/``: per learner and d the mean cost against roll-outs
  (``dof_{d}/cost/{learner}``), the figures, the PI² arm as an image, the table as text.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import torch

from torchpi2 import protocol, report, stats, sweep, sweep_flags
from torchpi2.cli import add_job_flags
from torchpi2.jobs import build
from torchpi2.learners import ADAPTIVE, GRADIENT
from torchpi2.logging import TensorBoardLogger
from torchpi2.plots import arm_paths, stroboscopic_arm
from torchpi2.report import significant
from torchpi2.study.arguments import TUNED_AT_NOISE, add_out, positive_int
from torchpi2.study.spec import TaskSpec
from torchpi2.tasks import THETA_SCALE
from torchpi2.tasks.base import EVALUATION_ROLLOUTS

LEARNERS = ("pi2", *GRADIENT, *(n for n in ADAPTIVE if n != "pycma"))
LABELS = {
    "pi2": "PI²",
    "reinforce": "REINFORCE",
    "gpomdp": "PG (GPOMDP)",
    "enac": "NAC (eNAC)",
    "pi2cma": "PI²-CMA",
    "pibb": "PI^BB",
    "cmaes": "CMA-ES",
}
DOFS = (2, 10, 50)
PAPER = {  # Section 5.3: final cost mean ± std, for 2, 10 and 50 DOFs
    "pi2": ((98000, 5000), (15700, 1300), (2800, 150)),
    "reinforce": ((125000, 2000), (22000, 700), (19500, 24000)),
    "gpomdp": ((128000, 2000), (28000, 23000), (27000, 40000)),
    "enac": ((113000, 10000), (48000, 8000), (22000, 2000)),
}
CHOICES = f"""Choices the paper leaves open that set the cost scale (see `torchpi2/tasks/arm.py`):

- **f in eq. 39** is the DMP's acceleration ÿ of each joint (rad/s²), as in the 1-DOF tasks.
- **No dt multiplier**: the costs are summed over the 50 time steps of 10 ms ("dt was absorbed as
  a constant multiplier", Table 2); the via-point term 1e8 ‖G − x‖² is added once, at 300 ms.
- **θ̃ = θ / THETA_SCALE** (THETA_SCALE = α_z β_z = {THETA_SCALE:g}) in the θ penalty
  0.5 θ̃ᵀθ̃: the forcing term as a fraction of the spring's initial pull, since the raw θ of a
  movement is in the hundreds; the paper does not say how its θ is scaled.
- Links of length 1/d (total length 1 m), start stretched along x, goal the semicircle whose
  last link touches the y-axis; the start θ is the fitted minimum-jerk DMP plus N(0, 0.1²) per
  run; exploration noise on the most active basis function only, held while it stays active.

These change the absolute cost (ours and the paper's differ by a d-dependent factor), not which
learner is better: compare the ratios between learners."""


def run(
    names: list[str],
    dof: int,
    runs: int,
    budget: int,
    seed: int,
    engine: sweep.Engine,
    noise: float = 0.0,
    criteria: tuple[str, ...] = ("final", "anytime"),
) -> dict[str, dict]:
    """Learn the ``dof``-DOF arm with each learner's settings, one trial per (learner,
    criterion) on ``engine``; curves, final movement and timing, keyed by the learner (its
    final-cost setting) and ``"{learner} (anytime)"`` where that setting differs.

    A failed update (a diverging gradient learner) ends that learner's run; its curve is kept up
    to the last good update and the table says where it stopped.
    """
    settings = protocol.criteria_settings(names, "arm", dof, noise, criteria)
    configs = {
        k: protocol.config(n, "arm", s, protocol.Budget(budget, 15), runs, seed, dof, noise=noise)
        for k, (n, s) in settings.items()
    }
    trials = engine.run(list(configs.values()), f"arm-{dof}")
    task = build(configs[names[0]]).task
    results = {}
    for (key, (name, setting)), trial in zip(settings.items(), trials, strict=True):
        theta = torch.as_tensor(trial.theta, dtype=task.dmp.dtype)
        with torch.no_grad():
            final = task.rollout(theta[0][None])
            initial = task.rollout(task.initial_theta()[None])
        results[key] = {
            "learner": name,
            "setting": setting,
            "config": configs[key],
            "curve": (np.asarray(trial.total_rollouts), np.asarray(trial.costs)),
            "final": final,
            "initial": initial,
            "task": task,
            "seconds": trial.wall_time_s,
            "failed": None if trial.ok else trial.status,
        }
    return results


def label(key: str) -> str:
    """The paper's name of a result key, e.g. "PG (GPOMDP) (anytime)"."""
    name, _, rest = key.partition(" ")
    return LABELS[name] + (f" {rest}" if rest else "")


def arm_polyline(task, rollout) -> torch.Tensor:
    """``[T + 1, L, 2]`` link origins along a roll-out, the start first."""
    with torch.no_grad():
        return task.link_positions(torch.cat([task.dmp.y0[None], rollout.position]))


def paths_figure(dof: int, results: dict):
    """Figure 3b,d,f: end-effector paths of every learner (run 0), the initial one, G, and the
    stroboscopic arm along PI²'s path."""
    task = next(iter(results.values()))["task"]
    arms = {"Initial": arm_polyline(task, next(iter(results.values()))["initial"])}
    arms.update(
        {label(n): arm_polyline(task, r["final"]) for n, r in results.items() if "(" not in n}
    )
    return arm_paths(
        {label: a[:, -1] for label, a in arms.items()},
        via=tuple(float(v) for v in task.via),
        arm=arms.get(LABELS["pi2"]),
        title=f"{dof} DOF: end-effector paths after learning",
    )


def arm_image(dof: int, results: dict) -> np.ndarray:
    """The stroboscopic sketch of PI²'s final movement as an ``[H, W, 3]`` uint8 image."""
    task = results["pi2"]["task"]
    arm = arm_polyline(task, results["pi2"]["final"])
    fig, ax = plt.subplots(figsize=(4.5, 4.0), dpi=80, constrained_layout=True)
    stroboscopic_arm(ax, arm)
    ax.plot(*arm[:, -1].numpy().T, lw=2, label="PI² end-effector")
    via = task.via.numpy()
    ax.plot([via[0]], [via[1]], "ko")
    ax.annotate("G", tuple(via), textcoords="offset points", xytext=(6, 4))
    ax.set_aspect("equal")
    ax.set(xlabel="x [m]", ylabel="y [m]", title=f"{dof}-DOF arm, PI² after learning")
    ax.legend(loc="lower left")
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return image


def measured(all_results: dict[int, dict], budget: int) -> dict[str, dict]:
    """Every (learner, criterion)'s measures per d (JSON-ready, :func:`torchpi2.report.measure`)
    with its setting, wall time and failure."""
    numbers: dict[str, dict] = {}
    for d, res in all_results.items():
        out = report.measure({k: r["curve"] for k, r in res.items()}, budget)
        for key, r in res.items():
            out[key].update(
                learner=r["learner"],
                setting=r["setting"].describe(),
                seconds=r["seconds"],
                failed=r["failed"],
            )
        numbers[str(d)] = out
    return numbers


def table(numbers: dict[str, dict], meta: dict) -> str:
    """The markdown report of :func:`measured`'s numbers (several runs of this script, one per
    d, combine into one: ``--combine``)."""
    dofs = [int(d) for d in numbers]
    learners = [n for n in next(iter(numbers.values())) if "(" not in n]
    paper_col = {d: DOFS.index(d) for d in dofs if d in DOFS}
    final = {
        (n, d): (numbers[str(d)][n]["final"][0], numbers[str(d)][n]["final_std"])
        for d in dofs
        for n in learners
    }
    head = "| algorithm | " + " | ".join(f"{d} DOFs (ours) | {d} DOFs (paper)" for d in dofs) + " |"
    rule = "|---|" + "---|---|" * len(dofs)
    noise = meta["dynamics_noise"]
    noisy = f", dynamics noise S = {noise:g}" if noise else ""
    commands = " and ".join(f"`{c}`" for c in meta["commands"])
    lines = [
        "## Multi-DOF via-point task (Section 5.3): final cost",
        "",
        f"{meta['runs']} runs per learner and d, {meta['budget']} roll-outs per run (15 per "
        f"update), seed {meta['seed']}{noisy}; noiseless cost of the final θ"
        + (f" (the mean of {EVALUATION_ROLLOUTS} noisy roll-outs on fixed draws)" if noise else "")
        + f", mean ± sample std over runs; {commands} took {meta['seconds']:.0f} s of learning "
        f"at load {meta['load']}. The final-cost settings; the intervals and the anytime settings "
        "are in the tables per d below.",
        "",
        head,
        rule,
    ]
    for n in learners:
        cells = []
        for d in dofs:
            paper = PAPER[n][paper_col[d]] if d in paper_col and n in PAPER else None
            cells += [significant(*final[n, d]), significant(*paper) if paper else "—"]
        lines.append(f"| {LABELS[n]} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "### Ratios: each learner's final cost / PI²'s",
        "",
        "The absolute scale depends on choices the paper leaves open (below); the ratios do not. "
        "Whether a learner ends below PI² beyond noise is the P column of the tables per d.",
        "",
        head,
        rule,
    ]
    for n in learners:
        cells = []
        for d in dofs:
            ours = final[n, d][0] / final["pi2", d][0]
            known = d in paper_col and n in PAPER
            paper = PAPER[n][paper_col[d]][0] / PAPER["pi2"][paper_col[d]][0] if known else None
            cells += [f"{ours:.2f}", "—" if paper is None else f"{paper:.2f}"]
        lines.append(f"| {LABELS[n]} | " + " | ".join(cells) + " |")
    lines += ["", "### Across d: each learner's final cost at d / at 2 DOFs", "", head, rule]
    base = dofs[0]
    for n in learners:
        cells = []
        for d in dofs:
            ours = final[n, d][0] / final[n, base][0]
            known = n in PAPER and d in paper_col and base in paper_col
            paper = PAPER[n][paper_col[d]][0] / PAPER[n][paper_col[base]][0] if known else None
            cells += [f"{ours:.3g}", "—" if paper is None else f"{paper:.3g}"]
        lines.append(f"| {LABELS[n]} | " + " | ".join(cells) + " |")
    for d in dofs:
        rows = []
        for key, v in numbers[str(d)].items():
            note = f" (stopped: {v['failed']})" if v["failed"] else ""
            rows.append(
                [
                    label(key),
                    v["setting"] + note,
                    *report.cells(v),
                    f"{v['initial']:.3g}",
                    f"{v['seconds']:.1f} s",
                ]
            )
        lines += [
            "",
            f"### {d} DOFs: every measure with its 95 % interval over runs",
            "",
            *report.markdown_table(
                ["algorithm", "setting", *report.HEADER, "initial cost", "wall time"], rows
            ),
        ]
    lines += ["", CHOICES, ""]
    return "\n".join(lines)


def combine(paths: list[str], out: Path) -> None:
    """``--combine``: one report and JSON of several runs' JSON files (e.g. one per d)."""
    parts = [json.loads(Path(p).read_text()) for p in paths]
    meta = dict(parts[0]["meta"])
    keys = ("runs", "seed", "budget", "dynamics_noise")
    if any(tuple(p["meta"][k] for k in keys) != tuple(meta[k] for k in keys) for p in parts):
        raise SystemExit(f"error: --combine: the files differ in {', '.join(keys)}")
    numbers = {d: v for p in parts for d, v in p["results"].items()}
    numbers = dict(sorted(numbers.items(), key=lambda kv: int(kv[0])))
    meta.update(
        dofs=[int(d) for d in numbers],
        commands=[c for p in parts for c in p["meta"]["commands"]],
        seconds=sum(p["meta"]["seconds"] for p in parts),
        load=" / ".join(p["meta"]["load"] for p in parts),
    )
    write(out, numbers, meta)


def write(out: Path, numbers: dict, meta: dict) -> str:
    """``arm_table{suffix}.md`` and ``.json`` from the numbers; the report's text."""
    suffix = f"_noise_{meta['dynamics_noise']:g}" if meta["dynamics_noise"] else ""
    text = table(numbers, meta)
    (out / f"arm_table{suffix}.md").write_text(text)
    report.write_json(out / f"arm_table{suffix}.json", meta, numbers)
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--dofs", type=positive_int, nargs="+", default=list(DOFS), help="arm DOFs d of the table"
    )
    parser.add_argument(
        "--learners",
        nargs="+",
        choices=LEARNERS,
        default=list(LEARNERS),
        help="learners of the table (default: all)",
    )
    add_job_flags(
        parser,
        {"runs": 30, "seed": 0, "dynamics_noise": 0.0},
        {"dynamics_noise": TUNED_AT_NOISE},
    )
    parser.add_argument(
        "--budget",
        type=int,
        default=protocol.budget_for("arm").total_rollouts,
        help="roll-outs per run (default: the protocol's, 1000 updates × 15)",
    )
    add_out(parser, "experiments/results")
    parser.add_argument(
        "--table-dir",
        metavar="DIR",
        help="write this run's arm_table.md/.json into DIR instead of --out (the figures still go "
        "to --out), to --combine it with other runs' later",
    )
    parser.add_argument(
        "--combine",
        nargs="+",
        metavar="JSON",
        help="no learning: one arm_table.md/.json in --out from these runs' JSON files",
    )
    sweep_flags.add_arguments(parser)
    args = parser.parse_args()
    if args.combine:
        combine(args.combine, Path(args.out))
        return
    args.command = shlex.join(["python", "experiments/arm_table.py", *sys.argv[1:]])
    engine = sweep_flags.engine_from_args(args, "arm_table")
    if "pi2" not in args.learners:
        parser.error("--learners: the table is relative to PI², include pi2")
    args.learners = ["pi2", *(n for n in args.learners if n != "pi2")]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    suffix = f"_noise_{args.dynamics_noise:g}" if args.dynamics_noise else ""
    part = "" if not args.table_dir else "_" + "_".join(map(str, args.dofs))  # runs side by side
    tb_dir = out / "tb" / f"arm{suffix}{part}"
    for old in tb_dir.glob("events.out.tfevents.*"):  # one run's logs, not an accumulation
        old.unlink()
    board = TensorBoardLogger(tb_dir)
    all_results: dict[int, dict] = {}
    start = time.perf_counter()
    for d in args.dofs:
        results = run(
            args.learners, d, args.runs, args.budget, args.seed, engine, args.dynamics_noise
        )
        for name, r in results.items():
            costs = r["curve"][1]
            status = f", stopped: {r['failed']}" if r["failed"] else ""
            print(
                f"{d:2d} DOFs {name:18s} {r['setting'].describe()}: {costs[0].mean():.4g} → "
                f"{significant(costs[-1].mean(), float(stats.std(costs[-1])))} "
                f"in {r['seconds']:.1f} s{status}",
                flush=True,
            )
        all_results[d] = results
        title = f"Figure 3: {d}-DOF arm, 15 roll-outs per update" + (
            f", dynamics noise S = {args.dynamics_noise:g}" if args.dynamics_noise else ""
        )
        curves = {label(n): r["curve"] for n, r in results.items() if "(" not in n}
        stem = TaskSpec("arm", d).label + suffix
        report.save_curves(curves, out / f"{stem}_curves", title)
        paths_figure(d, results).savefig(out / f"{stem}_paths.png", dpi=80)
        plt.close("all")
        report.log_curves(board, curves, title, prefix=f"dof_{d}/")
        board.log_figure(f"dof_{d}/paths", paths_figure(d, results), 0)
        board.log_image(f"dof_{d}/arm_pi2", arm_image(d, results), 0)
    numbers = measured(all_results, args.budget)
    meta = {
        "task": "arm",
        "dofs": args.dofs,
        "runs": args.runs,
        "seed": args.seed,
        "budget": args.budget,
        "dynamics_noise": args.dynamics_noise,
        "commands": [args.command],
        "seconds": time.perf_counter() - start,
        "load": report.load(),
    }
    text = write(Path(args.table_dir) if args.table_dir else out, numbers, meta)
    board.log_text("results", text)
    board.close()
    print(text)


if __name__ == "__main__":
    main()
