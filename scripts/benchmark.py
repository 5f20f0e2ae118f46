"""Throughput of batched PI²: roll-outs per second and time per update.

For B roll-outs × R runs and d DOFs, times (a) the batched roll-out and a full PI² update as
torchpi2 runs them and (b) a plain implementation that loops over time steps in Python (the
reference Euler loop for the roll-out, a per-time-step loop for the PI² update), and prints both
and their ratio.

    python scripts/benchmark.py                     # B = 15, R = 10, d = 1, 10, 50 on the CPU
    python scripts/benchmark.py --device cuda --dtype float32
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from torchpi2.dmp import DMP
from torchpi2.learners import PI2
from torchpi2.learners.base import Exploration, control_cost
from torchpi2.learners.pi2 import H


def loop_update(learner: PI2, noise: torch.Tensor, costs: torch.Tensor) -> torch.Tensor:
    """PI²'s δθ with a Python loop over time steps (same equations as :class:`PI2`)."""
    dmp, theta = learner.dmp, learner.theta
    T = dmp.n_steps
    per_step, weights = [], []
    cost_to_go = torch.zeros_like(costs[..., 0])
    rows = []
    for i in reversed(range(T)):
        g = dmp.basis[i]
        m_eps = g * (noise[..., i, :, :] * g).sum(-1, keepdim=True) / g.dot(g)
        cost_to_go = (
            cost_to_go
            + costs[..., i]
            + control_cost(theta[:, None] + m_eps, learner.control_weight)
        )
        rows.append((i, cost_to_go, m_eps))
    for i, s, m_eps in reversed(rows):
        low, high = s.min(1, keepdim=True).values, s.max(1, keepdim=True).values
        span = torch.where(high > low, high - low, torch.ones_like(high))
        p = torch.softmax(-H * (s - low) / span, dim=1)
        per_step.append((p[..., None, None] * m_eps).sum(1))
        weights.append((T - i) * dmp.kernels[i])
    num = sum(w * d for w, d in zip(weights, per_step, strict=True))
    return num / sum(weights)


def timed(fn, repeat: int) -> float:
    """Median seconds of ``fn()`` over ``repeat`` calls after one warm-up call."""
    fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        if torch.cuda.is_available():
            torch.cuda.synchronize()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rollouts", type=int, default=15, help="roll-outs per update B")
    parser.add_argument("--runs", type=int, default=10, help="independent runs R")
    parser.add_argument("--dofs", type=int, nargs="+", default=[1, 10, 50], help="DOFs d")
    parser.add_argument("--repeat", type=int, default=20, help="timed repetitions (median)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--dtype", choices=["float64", "float32"], default="float64")
    args = parser.parse_args()
    dtype = getattr(torch, args.dtype)
    B, R = args.rollouts, args.runs
    print(
        f"B = {B} roll-outs × R = {R} runs, T = 50 steps, p = 10, {args.device}, {args.dtype}, "
        f"{torch.get_num_threads()} threads; median of {args.repeat}"
    )
    print(
        f"{'d':>3} {'roll-outs/s':>12} {'loop':>10} {'ratio':>7} | "
        f"{'update ms':>10} {'loop ms':>9} {'ratio':>7}"
    )
    for d in args.dofs:
        dmp = DMP(torch.zeros(d), torch.ones(d), dtype=dtype, device=args.device)
        theta = dmp.fit_minimum_jerk().expand(R, -1, -1)
        learner = PI2(dmp, theta, rollouts=B, noise_std=10.0, control_weight=1e-3)
        gen = torch.Generator(device=args.device).manual_seed(0)
        ask = learner.ask(gen)
        costs = dmp.rollout(ask.params).acceleration.square().sum(-1)
        t_roll = timed(lambda ask=ask, dmp=dmp: dmp.rollout(ask.params), args.repeat)
        t_roll_loop = timed(
            lambda ask=ask, dmp=dmp: dmp.rollout_loop(ask.params), max(3, args.repeat // 4)
        )

        def update(learner=learner, ask=ask, costs=costs):
            state = learner.state_dict()
            learner.tell(Exploration(ask.params, ask.noise), costs)
            learner.load_state_dict(state)

        t_update = timed(update, args.repeat)
        t_update_loop = timed(
            lambda learner=learner, ask=ask, costs=costs: loop_update(learner, ask.noise, costs),
            max(3, args.repeat // 4),
        )
        delta = loop_update(learner, ask.noise, costs)
        check = learner._delta(ask.noise, costs, learner.immediate_costs(ask.noise, costs))[0]
        assert torch.allclose(delta, check, rtol=1e-6, atol=1e-6 * float(check.abs().max())), (
            "loop and batched PI² disagree"
        )
        n = B * R
        print(
            f"{d:>3} {n / t_roll:>12.0f} {n / t_roll_loop:>10.0f} {t_roll_loop / t_roll:>6.1f}× | "
            f"{1e3 * t_update:>10.2f} {1e3 * t_update_loop:>9.2f} {t_update_loop / t_update:>6.1f}×"
        )


if __name__ == "__main__":
    main()
