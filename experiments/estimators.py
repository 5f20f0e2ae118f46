"""Bias and variance of the policy-gradient estimators against the exact gradient.

    python experiments/estimators.py                   # reach and the 10-DOF arm
    python experiments/estimators.py --tasks reach --repeats 50

REINFORCE, GPOMDP and eNAC estimate the gradient of the expected cost from K noisy roll-outs;
the ``backprop`` learner gives the exact gradient ∇_θ J(θ) of the noiseless cost by autograd.

The target g is compared like with like, in two set-ups (the same σ for every estimator):

- ``constant`` exploration (every basis function perturbed, one draw per roll-out): the
  estimators target ∇_θ J itself, which is the ``backprop`` learner's gradient;
- ``active`` exploration (the paper's: noise on the most active basis function, held while it
  stays the most active): they target the gradient *along the exploration* (README, Comparison
  learners), g_j = Σ_t m_t,j ∂J/∂θ_t,j with m_t the exploration's mask: the exact gradient
  projected the same way, by autograd with respect to time-varying parameters θ_t.

In both, each basis function gets one draw per roll-out, so the exploration's Fisher matrix is
F = I / σ², and eNAC's natural gradient is multiplied by it to give a gradient estimate. The
roll-out cost J includes the control cost of θ + ε, as in the learners' updates. For each K,
``--repeats`` independent estimates at the same θ (the minimum-jerk fit of the task) give

- relative bias ‖E[ĝ] − g‖ / ‖g‖ (E over the repeats; its own Monte-Carlo error is about
  √(variance / repeats), drawn as a dotted line: below it the bias is not resolved), and
- relative variance E‖ĝ − E[ĝ]‖² / ‖g‖².

On ``reach`` J is quadratic in θ, so E[J(θ + ε)] = J(θ) + const and every unbiased estimator
has E[ĝ] = g exactly: any bias is from the estimator (the optimal baseline estimated from the
same roll-outs). On the arm, J is not quadratic (forward kinematics), so even the expected
gradient of the smoothed cost differs from g: a bias that more roll-outs do not remove.

Writes ``experiments/results/estimators.png`` and ``estimators.md``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import torch

from torchpi2.cli import add_job_flags
from torchpi2.learners import ENAC, GPOMDP, Backprop, Reinforce
from torchpi2.learners.core import control_cost
from torchpi2.learners.noise import NoiseSampler
from torchpi2.study.spec import TaskSpec

RESULTS = Path(__file__).resolve().parent / "results"
ESTIMATORS = {"REINFORCE": Reinforce, "GPOMDP": GPOMDP, "eNAC (natural gradient × F)": ENAC}
ROLLOUTS = (11, 15, 20, 30, 50, 100, 200, 500, 1000)
"""K per estimate; eNAC's per-DOF Fisher matrix needs at least p + 1 = 11."""
TASKS = (TaskSpec("reach"), TaskSpec("arm", 10))
MAX_BATCH = 4000
"""Most roll-outs per call (memory: the parameters of a roll-out are [T, d, p])."""


def estimates(cls, task, theta, sigma: float, mode: str, rollouts: int, repeats: int, seed: int):
    """``[repeats, d, p]`` independent gradient estimates of ``cls`` with K = ``rollouts``."""
    gen = torch.Generator().manual_seed(seed)
    chunk = max(1, MAX_BATCH // rollouts)
    out = []
    for start in range(0, repeats, chunk):
        runs = min(chunk, repeats - start)
        learner = cls(
            task.dmp,
            theta.expand(runs, *theta.shape),
            rollouts=rollouts,
            noise_std=sigma,
            learning_rate=1.0,
            control_weight=task.control_weight,
            exploration=mode,
        )
        ask = learner.ask(gen)
        immediate = learner.immediate_costs(ask.held_noise, task(ask.held_params))
        g = learner.gradient(ask.held_noise, immediate)
        out.append(g / sigma**2 if cls is ENAC else g)  # F = I / σ² turns g_nat into ∇J
    return torch.cat(out)


def exact_gradient(task, theta, mode: str) -> torch.Tensor:
    """``[d, p]`` Σ_t m_t ⊙ ∂J/∂θ_t by autograd, m_t the exploration's mask ``[T, p]``.

    ∂J/∂θ_t is the gradient with respect to the parameters applied at step t (J with the
    control cost of each step, as the learners see it). With ``constant`` exploration m_t = 1
    and this is ∇_θ J, checked against the ``backprop`` learner's gradient.
    """
    dmp = task.dmp
    per_step = theta.expand(1, 1, dmp.n_steps, *theta.shape).clone().requires_grad_(True)
    learner = Backprop(dmp, theta, control_weight=task.control_weight)
    J = task(per_step).sum() + control_cost(per_step, learner.control_weight).sum()
    (grad,) = torch.autograd.grad(J, per_step)
    mask = NoiseSampler(dmp, mode).mask  # [T, p]
    projected = (grad[0, 0] * mask[:, None, :]).sum(0)
    if mode == "constant":
        _, full = learner.gradient(task)
        torch.testing.assert_close(projected, full[0])
    return projected


def measure(spec: TaskSpec, mode: str, sigma: float, repeats: int, seed: int) -> dict:
    task = spec.build()
    theta = task.initial_theta()
    exact = exact_gradient(task, theta, mode)
    norm2 = float(exact.square().sum())
    rows = {}
    for label, cls in ESTIMATORS.items():
        bias, var = [], []
        for k in ROLLOUTS:
            g = estimates(cls, task, theta, sigma, mode, k, repeats, seed + k)
            mean = g.mean(0)
            bias.append(float((mean - exact).square().sum() / norm2) ** 0.5)
            var.append(float((g - mean).square().sum((1, 2)).mean() / norm2))
        rows[label] = (bias, var)
    return {"rows": rows, "gradient_norm": norm2**0.5}


def figure(results: dict, repeats: int, path: Path) -> None:
    fig, axes = plt.subplots(
        2, len(results), figsize=(4.6 * len(results), 7.5), squeeze=False, constrained_layout=True
    )
    for col, (name, res) in enumerate(results.items()):
        ax_b, ax_v = axes[0, col], axes[1, col]
        for i, (label, (bias, var)) in enumerate(res["rows"].items()):
            color = f"C{i}"
            ax_b.loglog(ROLLOUTS, bias, "o-", color=color, label=label)
            floor = [(v / repeats) ** 0.5 for v in var]
            ax_b.loglog(ROLLOUTS, floor, ":", color=color, lw=1)
            ax_v.loglog(ROLLOUTS, var, "o-", color=color, label=label)
        ax_b.set_title(f"{name}\nrelative bias ‖E[ĝ] − g‖ / ‖g‖", fontsize=10)
        ax_v.set_title(f"{name}\nrelative variance E‖ĝ − E[ĝ]‖² / ‖g‖²", fontsize=10)
        for ax in (ax_b, ax_v):
            ax.set_xlabel("roll-outs per estimate K")
            ax.grid(True, which="both", alpha=0.3)
        ax_b.legend(fontsize=8, title="dotted: Monte-Carlo error of the bias", title_fontsize=7)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def table(results: dict) -> str:
    lines = []
    for name, res in results.items():
        lines += [
            f"### {name} (‖∇J‖ = {res['gradient_norm']:.4g})",
            "",
            "| estimator | " + " | ".join(f"K={k}" for k in ROLLOUTS) + " |",
            "|---" * (len(ROLLOUTS) + 1) + "|",
        ]
        for label, (bias, var) in res["rows"].items():
            lines.append(f"| {label}: bias | " + " | ".join(f"{b:.3g}" for b in bias) + " |")
            lines.append(f"| {label}: variance | " + " | ".join(f"{v:.3g}" for v in var) + " |")
        lines.append("")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    keys = [spec.key for spec in TASKS]
    parser.add_argument(
        "--tasks", nargs="+", choices=sorted(keys), default=keys, help="tasks (default: all)"
    )
    parser.add_argument("--noise", type=float, default=2.0, help="exploration std σ (θ units)")
    parser.add_argument("--repeats", type=int, default=200, help="estimates per K")
    add_job_flags(parser, {"seed": 0})
    args = parser.parse_args()
    start = time.perf_counter()
    results = {
        f"{spec}, {mode} exploration": measure(spec, mode, args.noise, args.repeats, args.seed)
        for spec in map(TaskSpec.parse, args.tasks)
        for mode in ("constant", "active")
    }
    RESULTS.mkdir(parents=True, exist_ok=True)
    figure(results, args.repeats, RESULTS / "estimators.png")
    text = table(results)
    command = (
        f"python experiments/estimators.py --tasks {' '.join(args.tasks)} --noise {args.noise:g} "
        f"--repeats {args.repeats} --seed {args.seed}"
    )
    (RESULTS / "estimators.md").write_text(
        f"# Gradient estimators against the exact gradient\n\n`{command}` "
        f"(σ = {args.noise:g}, θ = the minimum-jerk fit)\n\n{text}"
    )
    print(text)
    print(f"{time.perf_counter() - start:.1f} s; wrote {RESULTS / 'estimators.png'}")


if __name__ == "__main__":
    main()
