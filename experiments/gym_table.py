"""Every learner on Gymnasium's Reacher-v5, and PI² on Pusher-v5 (docs/gym.md's tables).

    OMP_NUM_THREADS=1 python experiments/gym_table.py            # both tables
    OMP_NUM_THREADS=1 python experiments/gym_table.py --only pusher

Protocol (a reduced form of :mod:`torchpi2.protocol`, whose full search does not fit Gymnasium's
Python stepping on a shared 2-core machine): every learner gets the protocol's budget on Reacher,
``default_updates × default_rollouts`` = 1000 roll-outs per run (K = 10 per update: PI² and
PoWER reuse 5 and run 199 updates, the others run 100 updates of 10, eNAC 90 of 11, the fewest
its Fisher matrix takes); Pusher and the noise search use half of it (505 roll-outs, PI²'s 100
default updates); 10 runs on env seeds 0-9 (run r resets with seed r) from
generator seed 0. Each learner uses its documented default: the task's noise std for PI², PoWER
and the gradient learners, the learner's own initial std for PI²-CMA, PI^BB and CMA-ES. The
gradient learners have no default learning rate; theirs is picked on a 10× grid (extended at
its upper edge, then refined in 2× steps) with 3 runs on env seeds 1000-1002 (generator seed
1000) and 300 roll-outs, the lowest final cost among stable ones, never on the reporting seeds.
``--only noise`` runs PI² on env seeds 100-109 with the forcing term faded by the phase and not,
and two noise stds (how the default was chosen).

Columns: the resting seed's episode cost (−return) and the final one, mean over runs; the final
÷ initial per run (mean, worst); the runs at or below 0.6× their start after 100 updates (PI²'s
goal) and at the end; roll-outs until the mean cost is 0.6× its start; the mean final cost ÷ the
best learner's, with a 95 % bootstrap interval over runs.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np

from torchpi2 import LEARNERS, TrainConfig, build
from torchpi2.cli import add_job_flags
from torchpi2.learners import GRADIENT
from torchpi2.protocol import Budget, budget_for
from torchpi2.report import markdown_table, mean_rollouts_to
from torchpi2.tasks import TASKS

RESULTS = Path(__file__).parent / "results"
RAW = RESULTS / "gym_reacher_runs"
"""Raw noiseless costs per learner (JSON), so learners can run in separate processes."""
ORDER = ("pi2", "power", "pi2cma", "pibb", "cmaes", "reinforce", "gpomdp", "enac")
RATES = (1e-1, 1.0, 1e1, 1e2, 1e3, 1e4)
MAX_EXTENSIONS = 2
"""10× steps; below 0.1 no learner moved (a first grid 1e-4 … 1 left every cost at its start)."""
GOAL, GOAL_UPDATES = 0.6, 100


def learn(
    learner: str,
    env: str,
    budget: Budget,
    runs: int,
    env_seed: int,
    seed: int,
    learning_rate: float | None = None,
    noise_std: float | None = None,
    phase_gated: bool = False,
) -> dict[str, Any]:
    """One batch of ``runs`` runs; noiseless costs ``[U + 1, R]`` and roll-outs ``[U + 1]``."""
    cls = LEARNERS[learner]
    reuse = cls.defaults(TASKS["gym"])["reuse"]  # the task's 5 where the learner can reuse
    if learner == "enac":  # its per-DOF Fisher matrix has p + 1 = 11 unknowns
        budget = Budget(budget.total_rollouts, max(budget.per_update, 11))
    config = TrainConfig(
        task="gym",
        learner=learner,
        runs=runs,
        seed=seed,
        rollouts=budget.per_update,
        reuse=reuse,
        updates=budget.updates(reuse),
        learning_rate=learning_rate,
        noise_std=noise_std,
        progress=False,
        task_options={"env": env, "env_seed": env_seed, "phase_gated": phase_gated},
    )
    start = time.perf_counter()
    job = build(config)
    history = job.learn()
    job.task.close()
    return {
        "costs": history.costs.cpu().numpy(),
        "rollouts": np.array(history.total_rollouts),
        "failure": history.failure,
        "seconds": time.perf_counter() - start,
        "updates": job.learner.updates,
        "noise_std": job.config.noise_std,
        "learning_rate": learning_rate,
    }


def pick_rate(learner: str, env: str) -> tuple[float, list[str]]:
    """The gradient learner's learning rate on the search seeds, and the search's log lines: the
    10× grid :data:`RATES`, extended by 10× while the best is on its upper edge (at most
    :data:`MAX_EXTENSIONS` times), then 0.5× and 2× around the best (the protocol's rules)."""
    tried: dict[float, float] = {}
    lines: list[str] = []

    def trial(rate: float) -> None:
        out = learn(learner, env, Budget(300, 10), 3, 1000, 1000, rate)
        c = out["costs"]
        stable = out["failure"] is None and np.isfinite(c).all() and (c[-1] < c[0]).all()
        tried[rate] = float(c[-1].mean()) if stable else math.inf
        lines.append(f"{learner} α {rate:g}: final {tried[rate]:.4g} ({out['seconds']:.0f} s)")

    for rate in RATES:
        trial(rate)
    for _ in range(MAX_EXTENSIONS):
        best = min(tried, key=tried.__getitem__)
        if best != max(tried):
            break
        trial(10 * best)
    best = min(tried, key=tried.__getitem__)
    for factor in (0.5, 2.0):
        if best * factor not in tried:
            trial(best * factor)
    return min(tried, key=tried.__getitem__), lines


def bootstrap_ratio(a: np.ndarray, b: np.ndarray, reps: int = 4000) -> tuple[float, float]:
    """95 % percentile bootstrap interval of mean(a) / mean(b), runs resampled jointly."""
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(a), size=(reps, len(a)))
    ratios = a[idx].mean(1) / b[idx].mean(1)
    return float(np.quantile(ratios, 0.025)), float(np.quantile(ratios, 0.975))


def load() -> str:
    """The machine's load averages (1, 5, 15 min)."""
    return ", ".join(f"{x:.1f}" for x in os.getloadavg())


def reacher_run(learner: str, runs: int, budget: Budget) -> None:
    """Learn with ``learner`` (after its learning-rate search) and keep the raw result."""
    rate, lines = None, []
    if learner in GRADIENT:
        rate, lines = pick_rate(learner, "Reacher-v5")
    out = learn(learner, "Reacher-v5", budget, runs, 0, 0, rate)
    out = {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in out.items()}
    RAW.mkdir(parents=True, exist_ok=True)
    (RAW / f"{learner}.json").write_text(json.dumps({**out, "search": lines, "load": load()}))
    print(learner, f"{out['seconds']:.0f} s", load(), flush=True)


def reacher(runs: int, learners: list[str]) -> list[str]:
    budget = budget_for("gym")
    for learner in learners:
        reacher_run(learner, runs, budget)
    results, log = {}, []
    for learner in ORDER:
        if not (RAW / f"{learner}.json").exists():
            continue
        raw = json.loads((RAW / f"{learner}.json").read_text())
        raw["costs"], raw["rollouts"] = np.array(raw["costs"]), np.array(raw["rollouts"])
        results[learner], log = raw, log + raw["search"]
    finals = {k: v["costs"][-1] for k, v in results.items() if v["failure"] is None}
    best = min(finals, key=lambda k: finals[k].mean())
    rows = []
    for learner, out in results.items():
        c, n = out["costs"], out["rollouts"]
        ratio = c[-1] / c[0]
        at100 = c[min(GOAL_UPDATES, len(c) - 1)] / c[0]
        hit = mean_rollouts_to(c, n, 1 / GOAL)
        lo, hi = bootstrap_ratio(c[-1], finals[best]) if learner in finals else (math.nan,) * 2
        setting = f"σ {out['noise_std']:g}" + (
            f", α {out['learning_rate']:g}" if out["learning_rate"] is not None else ""
        )
        rows.append(
            [
                learner,
                setting,
                out["updates"],
                f"{c[0].mean():.3g}",
                f"{-c[-1].mean():.3g} ± {c[-1].std():.2g}",
                f"{ratio.mean():.2f} / {ratio.max():.2f}",
                f"{int((at100 <= GOAL).sum())}/{c.shape[1]}",
                f"{int((ratio <= GOAL).sum())}/{c.shape[1]}",
                "—" if hit is None else hit,
                f"{c[-1].mean() / finals[best].mean():.2f} [{lo:.2f}, {hi:.2f}]",
                f"{out['seconds']:.0f}",
            ]
        )
    header = [
        "learner",
        "setting",
        "updates",
        "initial cost",
        "final return",
        "final ÷ initial (mean / worst run)",
        "runs ≤ 0.6× at update 100",
        "runs ≤ 0.6× at the end",
        "roll-outs to 0.6× (mean)",
        "final cost ÷ best (95 % CI)",
        "s",
    ]
    loads = "; ".join(f"{k} {v['load']}" for k, v in results.items())
    text = [
        f"Reacher-v5, {runs} runs (env seeds 0-{runs - 1}), {budget.total_rollouts} roll-outs per "
        "run, "
        f"{budget.per_update} per update; best: {best}. Load (1, 5, 15 min) at the end of each "
        f"learner: {loads}.",
        "",
        *markdown_table(header, rows),
        "",
        "Learning-rate search (3 runs, env seeds 1000-1002, 300 roll-outs):",
        "",
        *[f"- {line}" for line in log],
    ]
    return write("gym_reacher.md", text)


def pusher(runs: int) -> list[str]:
    out = learn("pi2", "Pusher-v5", Budget(505, 10), runs, 0, 0)
    c = out["costs"]
    ratio = c[-1] / c[0]
    rows = [
        [
            "pi2",
            f"σ {out['noise_std']:g}",
            out["updates"],
            f"{-c[0].mean():.3g} ± {c[0].std():.2g}",
            f"{-c[-1].mean():.3g} ± {c[-1].std():.2g}",
            f"{ratio.mean():.3f} / {ratio.max():.3f}",
            f"{int((c[-1] < c[0]).sum())}/{c.shape[1]}",
            f"{out['seconds']:.0f}",
        ]
    ]
    header = [
        "learner",
        "setting",
        "updates",
        "initial return",
        "final return",
        "final ÷ initial cost (mean / worst run)",
        "runs improved",
        "s",
    ]
    text = [
        f"Pusher-v5, {runs} runs (env seeds 0-{runs - 1}), 505 roll-outs per run (100 updates "
        f"of 10, 5 reused). Machine load {load()} at the end.",
        "",
        *markdown_table(header, rows),
    ]
    return write("gym_pusher.md", text)


def write(name: str, lines: list[str]) -> list[str]:
    """Write a table's ``lines`` to ``experiments/results/NAME`` and return them."""
    (RESULTS / name).write_text("\n".join(lines) + "\n")
    return lines


def noise(runs: int) -> list[str]:
    """PI²'s default noise std, chosen on env seeds 100-109, and the phase gate's cost."""
    rows = []
    for gated, sigma in ((True, 200.0), (False, 20.0), (False, 50.0)):
        out = learn("pi2", "Reacher-v5", Budget(505, 10), runs, 100, 100, None, sigma, gated)
        ratio = out["costs"][-1] / out["costs"][0]
        rows.append(
            [
                "faded by the phase (eq. 31)" if gated else "not faded",
                f"{sigma:g}",
                f"{ratio.mean():.2f}",
                f"{ratio.max():.2f}",
                f"{int((ratio <= GOAL).sum())}/{runs}",
                f"{out['seconds']:.0f}",
            ]
        )
        print(rows[-1], flush=True)
    header = ["forcing term", "σ", "final ÷ initial (mean)", "worst run", "runs ≤ 0.6×", "s"]
    text = [
        f"PI² on Reacher-v5, {runs} runs on env seeds 100-{99 + runs} (generator seed 100), "
        f"100 updates of 10 roll-outs, 5 reused. Load {load()} at the end.",
        "",
        *markdown_table(header, rows),
    ]
    return write("gym_noise.md", text)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument(
        "--only", choices=("reacher", "pusher", "noise"), help="one table (default: all three)"
    )
    add_job_flags(p, {"runs": 10})
    p.add_argument(
        "--learners",
        nargs="*",
        default=list(ORDER),
        choices=ORDER,
        help="learners to run now (the table takes every one in results/gym_reacher_runs/)",
    )
    args = p.parse_args()
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False
    ).stdout.strip()
    print(f"commit {commit}, load {load()}")
    if args.only in (None, "reacher"):
        print("\n".join(reacher(args.runs, args.learners)))
    if args.only == "noise":
        print("\n".join(noise(args.runs)))
    if args.only in (None, "pusher"):
        print("\n".join(pusher(args.runs)))


if __name__ == "__main__":
    main()
