"""The best cost each reproduction task allows, found with the exact gradient (``backprop``).

    python experiments/optimum.py                      # reach, viapoint, arm 2/10/50 DOF
    python experiments/optimum.py --tasks arm:10 --updates 500

For every task of the reproduction tables (Figure 1c/1d: ``reach``; Figure 2: ``viapoint``;
Section 5.3: ``arm`` with 2, 10 and 50 DOFs) the ``backprop`` learner runs 10 seeded runs as one
batch, as ``train.py --learner backprop --runs 10`` starts them (θ of the minimum-jerk fit plus
N(0, 0.1²) per run), on the same noiseless cost J the learning curves show, with Adam and a
linearly decaying step; then L-BFGS (``torch.optim.LBFGS``, strong-Wolfe line search, on the
same autograd gradient) polishes all runs at once until it stops improving. The row is the best
run's J. Each model-free learner's final cost from the README's tables (10 runs, 1000 updates,
seed 0) is divided by it.

Where the optimum is global: J of ``reach`` is a positive-definite quadratic in θ (the roll-out
is linear in θ, every cost term a square), so its minimiser is unique and the script checks it
against one Newton step with the autograd Hessian; J of ``viapoint`` is 1e8 (0.25 − y_300ms)²
with y linear in θ, so its minimum is 0. The arm's J goes through forward kinematics (sines and
cosines of the joint angles): the optimum is local, the best of the minima the 10 runs reach
from nearby starts.

Writes ``optimum.md`` into ``--out`` (``experiments/results``).
"""

from __future__ import annotations

import argparse
import time

import torch

from torchpi2.cli import add_job_flags
from torchpi2.jobs import TrainConfig, build
from torchpi2.study.arguments import add_out
from torchpi2.study.spec import TaskSpec

README_FINAL = {
    # Final noiseless cost (mean over 10 runs, 1000 updates, seed 0) of each learner, as the
    # README's tables report them (Figures 1c, 1d, 2 and the Section 5.3 table).
    "reach (Figure 1c, 15 roll-outs)": (
        TaskSpec("reach"),
        {"pi2": 3.995e4, "reinforce": 6.545e4, "gpomdp": 6.379e4, "enac": 6.596e4},
    ),
    "reach (Figure 1d, 2 roll-outs)": (
        TaskSpec("reach"),
        {"pi2": 9.579e4, "reinforce": 6.633e4, "gpomdp": 6.51e4},
    ),
    "viapoint (Figure 2)": (
        TaskSpec("viapoint"),
        {"pi2": 35.63, "reinforce": 6.954, "gpomdp": 6.951, "enac": 4.631, "power": 0.3526},
    ),
    "arm, 2 DOFs": (
        TaskSpec("arm", 2),
        {"pi2": 9960, "reinforce": 9930, "gpomdp": 9800, "enac": 21600},
    ),
    "arm, 10 DOFs": (
        TaskSpec("arm", 10),
        {"pi2": 2520, "reinforce": 4380, "gpomdp": 4160, "enac": 4960},
    ),
    "arm, 50 DOFs": (
        TaskSpec("arm", 50),
        {"pi2": 1010, "reinforce": 2630, "gpomdp": 3800, "enac": 7100},
    ),
}
TASKS = tuple(dict.fromkeys(spec for spec, _ in README_FINAL.values()))
"""The tasks of the tables, in their order."""
LEARNING_RATE = {"reach": 10.0, "viapoint": 10.0, "arm": 100.0}
"""Adam's initial step: the largest of the probed α ∈ {1, 3, 10, 30, 100} that converged."""


def optimise(spec: TaskSpec, runs: int, updates: int, polish: int, seed: int) -> dict:
    """Adam (``updates``) then L-BFGS (at most ``polish`` iterations) on the task ``spec``."""
    job = build(
        TrainConfig(
            task=spec.name,
            learner="backprop",
            runs=runs,
            seed=seed,
            updates=updates,
            learning_rate=LEARNING_RATE[spec.name],
            task_options={"dof": spec.dof} if spec.dof else {},
            learner_options={"lr_decay": updates},
        )
    )
    task, learner = job.task, job.learner
    start = time.perf_counter()
    adam = job.learn().costs[-1]
    theta = learner.theta.clone().requires_grad_(True)
    lbfgs = torch.optim.LBFGS(
        [theta],
        lr=1.0,
        max_iter=polish,
        history_size=50,
        tolerance_grad=0.0,
        tolerance_change=0.0,
        line_search_fn="strong_wolfe",
    )

    def closure() -> torch.Tensor:
        lbfgs.zero_grad()
        J = learner.noiseless_cost(task, theta).sum()
        J.backward()
        return J

    lbfgs.step(closure)
    with torch.no_grad():
        final = learner.noiseless_cost(task, theta)
    result = {
        "name": spec.key,
        "adam": adam,
        "final": final,
        "iterations": lbfgs.state[theta]["n_iter"],
        "seconds": time.perf_counter() - start,
        "newton": None,
    }
    if spec.name == "reach":  # a quadratic: one Newton step from anywhere is the minimiser
        theta0 = task.initial_theta().flatten()

        def cost(flat: torch.Tensor) -> torch.Tensor:
            return learner.noiseless_cost(task, flat.reshape(1, *learner.theta.shape[1:]))[0]

        hessian = torch.autograd.functional.hessian(cost, theta0)
        grad = torch.autograd.functional.jacobian(cost, theta0)
        result["newton"] = float(cost(theta0 - torch.linalg.solve(hessian, grad)))
    return result


def fmt(x: float) -> str:
    return f"{x:.4g}"


def table(results: dict[TaskSpec, dict]) -> str:
    """The optimum of every task in ``results`` and each learner's final cost divided by it."""
    lines = [
        "| task | optimum (best of runs) | all runs (min – max) | Adam alone (best) | "
        "L-BFGS iterations | time |",
        "|---|---|---|---|---|---|",
    ]
    for spec, r in results.items():
        lines.append(
            f"| {spec.key} | {fmt(float(r['final'].min()))} | {fmt(float(r['final'].min()))} – "
            f"{fmt(float(r['final'].max()))} | {fmt(float(r['adam'].min()))} | "
            f"{r['iterations']} | {r['seconds']:.1f} s |"
        )
    lines += ["", "Each learner's final cost (README tables) divided by the optimum:", ""]
    lines += ["| table | optimum | pi2 | reinforce | gpomdp | enac | power |", "|---" * 7 + "|"]
    for label, (spec, finals) in README_FINAL.items():
        if spec not in results:
            continue
        best = float(results[spec]["final"].min())
        cells = []
        for learner in ("pi2", "reinforce", "gpomdp", "enac", "power"):
            if learner not in finals:
                cells.append("—")
            elif best <= 1e-12:
                cells.append("n/a")  # the minimum is 0: the final cost is all excess
            else:
                cells.append(f"{finals[learner] / best:.2f}")
        lines.append(f"| {label} | {fmt(best)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    keys = [spec.key for spec in TASKS]
    parser.add_argument(
        "--tasks", nargs="+", choices=keys, default=keys, help="tasks (default: all)"
    )
    parser.add_argument("--updates", type=int, default=2000, help="Adam updates")
    parser.add_argument("--polish", type=int, default=5000, help="most L-BFGS iterations")
    add_job_flags(parser, {"runs": 10, "seed": 0})
    add_out(parser, "experiments/results")
    args = parser.parse_args()
    results = {}
    for spec in map(TaskSpec.parse, args.tasks):
        r = optimise(spec, args.runs, args.updates, args.polish, args.seed)
        results[spec] = r
        extra = f", Newton step from the fit {r['newton']:.6g}" if r["newton"] is not None else ""
        print(
            f"{spec}: optimum {float(r['final'].min()):.6g} (runs {float(r['final'].min()):.6g}"
            f" – {float(r['final'].max()):.6g}; Adam alone {float(r['adam'].min()):.6g}; "
            f"{r['iterations']} L-BFGS iterations{extra}; {r['seconds']:.1f} s)",
            flush=True,
        )
    text = table(results)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    command = "python experiments/optimum.py " + " ".join(
        f"--{k} {' '.join(v) if isinstance(v, list) else v}"
        for k, v in vars(args).items()
        if k != "out"
    )
    page = f"# Optimum of every reproduction task\n\n`{command}`\n\n{text}\n"
    (args.out / "optimum.md").write_text(page)


if __name__ == "__main__":
    main()
