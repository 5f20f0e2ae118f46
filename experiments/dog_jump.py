"""Reproduce the robot-dog gap jump of Section 5.4 (Figures 4b and 5).

    python experiments/dog_jump.py                                           # 30 runs × 100 trials
    python experiments/dog_jump.py --runs 10 --sweep 50,75,100,150,200,300,500,1000 # noise sweep

PI² on the ``dog`` task with its defaults: 10 roll-outs for the first update, then the best 5
kept and 5 new per update, 19 updates = 100 trials (roll-outs) per run; the runs are learned at
once as one batch. Writes to ``--out`` (``experiments/results/dog/``):

- ``learning_curve.png``: noiseless cost against trials, the mean with its 95 % band over runs,
  log x-axis (Figure 4b); ``distance_curve.png``: the jump distance (nose x displacement) the
  same way;
- ``frames.png``: the seed jump (top) and a learned one (bottom, the run with the median final
  distance) as image sequences (Figure 5), rendered by MuJoCo (``MUJOCO_GL=egl``) or, where
  OpenGL is missing, drawn from the kinematics;
- ``side_by_side.png``: the same frames, seed left and learned right; ``jump.gif``: both jumps
  as a short animation (40 ms steps);
- ``jumps.png``: nose x and torso height against time and the final poses, before and after;
- ``results.md`` / ``results.json``: the numbers, with the paper's claims beside; means with
  their 95 % bootstrap intervals over runs (:mod:`torchpi2.stats`);
- TensorBoard logs (scalars against trials, the figures, the frame images, the table) under
  ``--tb`` (``experiments/results/tb/dog/``, not committed).

``--sweep`` instead learns ``--runs`` runs for each noise std with seeds 0 and 1 and writes
``sweep.md``: how the task's ``default_noise_std`` was chosen.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import argparse
import json
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import torch

from torchpi2 import stats
from torchpi2.cli import add_job_flags
from torchpi2.logging import TensorBoardLogger
from torchpi2.plots import learning_curves
from torchpi2.report import interval_cell, mean_std
from torchpi2.study.arguments import add_out
from torchpi2.study.dog import learn, outcome
from torchpi2.tasks.dog import Dog

FRAME_TIMES = (0.3, 0.45, 0.55, 0.65, 0.8, 2.0)
"""Times [s] of the frames of Figure 5: crouch, push, flight, tuck, landing, at rest."""
GIF_TIMES = (*(round(0.04 * i, 2) for i in range(1, 38)), 2.0)
"""Times [s] of the GIF frames: every 40 ms through the movement and the hold's start, then rest."""
PAPER_CONVERGENCE = "converged after about 30 trials (5 updates)"
PAPER_PROGRESS = "about 15 cm more forward progress"
PAPER_ACROSS = "yes: the entire body comes to rest across"


def frames_figure(rows: dict[str, np.ndarray]) -> plt.Figure:
    """Rows of frames ``[N, H, W, 3]``, labelled by row and time (Figure 5)."""
    n = len(FRAME_TIMES)
    fig, axes = plt.subplots(len(rows), n, figsize=(1.7 * n, 1.4 * len(rows)), squeeze=False)
    for r, (label, images) in enumerate(rows.items()):
        for c, image in enumerate(images):
            axes[r, c].imshow(image)
            axes[r, c].set(xticks=[], yticks=[])
            if r == 0:
                axes[r, c].set_title(f"t = {FRAME_TIMES[c]:.2f} s", fontsize=7)
        axes[r, 0].set_ylabel(label, fontsize=7)
    fig.subplots_adjust(left=0.03, right=0.997, top=0.92, bottom=0.01, wspace=0.03, hspace=0.03)
    return fig


def curve_figure(trials: np.ndarray, values: np.ndarray, ylabel: str, gap: float) -> plt.Figure:
    """The mean of ``values [U + 1, R]`` with its 95 % band against trials, log x-axis."""
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    x, (mean, low, high) = np.maximum(trials, 1), stats.band(values)
    ax.plot(x, mean, label="PI²")
    ax.fill_between(x, low, high, alpha=0.2)
    ax.axhline(gap, color="0.6", ls="--", lw=0.8, label="gap width")
    ax.set_xscale("log")
    ax.set(xlabel="Number of trials (roll-outs)", ylabel=ylabel, title="jump distance")
    ax.legend()
    return fig


def render(task: Dog, rollouts: dict) -> tuple[dict[str, np.ndarray], str]:
    """Frames of each roll-out at :data:`FRAME_TIMES` and the renderer that made them."""
    for renderer in ("mujoco", "drawn"):
        try:
            images = {
                k: task.frames(r, FRAME_TIMES, 150, 200, renderer) for k, r in rollouts.items()
            }
        except Exception as err:  # no OpenGL: draw them instead
            print(f"MuJoCo rendering failed ({type(err).__name__}: {err}); drawing the frames")
            continue
        return images, renderer
    raise AssertionError("unreachable: the drawn renderer needs no OpenGL")


def write_side_by_side(task: Dog, rollouts: dict, renderer: str, out: Path) -> None:
    """``side_by_side.png`` (seed left, learned right, one row per :data:`FRAME_TIMES`) and
    ``jump.gif`` (the same pair at :data:`GIF_TIMES`, 80 ms per frame)."""
    from PIL import Image

    def pairs(times: tuple[float, ...], height: int, width: int) -> np.ndarray:
        seed, learned = (task.frames(r, times, height, width, renderer) for r in rollouts.values())
        gap = np.full((*seed.shape[:2], 4, 3), 255, dtype=np.uint8)
        return np.concatenate([seed, gap, learned], axis=2)  # [N, H, 2 W + 4, 3]

    rows = pairs(FRAME_TIMES, 150, 200)
    Image.fromarray(np.concatenate(list(rows), axis=0)).save(out / "side_by_side.png")
    frames = [Image.fromarray(f).quantize(64) for f in pairs(GIF_TIMES, 120, 160)]
    durations = [80] * (len(frames) - 1) + [1200]
    frames[0].save(
        out / "jump.gif", save_all=True, append_images=frames[1:], duration=durations, loop=0
    )


def reproduce(args: argparse.Namespace) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    task = Dog()
    build_s = time.perf_counter() - start
    res = learn(task, args.runs, args.seed, args.noise_std)
    wall = time.perf_counter() - start
    single = learn(task, 1, args.seed + 1000, args.noise_std, track=False)["seconds"]
    learner, config = res["learner"], res["config"]
    costs, trials, distance = res["costs"], res["trials"], res["distance"]
    seed_theta = task.initial_theta()
    before, after = outcome(task, seed_theta[None]), outcome(task, learner.theta)
    gain = distance[-1] - distance[0]
    pick = int(np.argsort(after["distance"])[len(after["distance"]) // 2])

    curves = {"PI²": (trials, costs)}
    cost_fig = learning_curves(curves, title=f"Figure 4b: dog jump, {args.runs} runs")
    cost_fig.axes[0].set_xlabel("Number of trials (roll-outs)")
    cost_fig.savefig(out / "learning_curve.png", dpi=80)
    plt.close(cost_fig)
    dist_label = "Nose x displacement [m] (mean, 95 % interval)"
    dist_fig = curve_figure(trials, distance, dist_label, task.gap)
    dist_fig.savefig(out / "distance_curve.png", dpi=80)
    plt.close(dist_fig)
    rollouts = {
        "before": task.rollout(seed_theta[None]),
        "after": task.rollout(learner.theta[pick][None]),
    }
    labels = {"seed (before)": rollouts["before"], f"learned, run {pick}": rollouts["after"]}
    jumps = task.figure(labels)
    jumps.savefig(out / "jumps.png", dpi=70)
    plt.close(jumps)
    frames, renderer = render(task, rollouts)
    strip = frames_figure(frames)
    strip.savefig(out / "frames.png", dpi=100)
    plt.close(strip)
    write_side_by_side(task, rollouts, renderer, out)

    mean = costs.mean(1)
    at30 = int(np.nonzero(trials >= 30)[0][0])
    decrease = mean[0] - mean[-1]
    reach90 = int(trials[np.nonzero(mean <= mean[0] - 0.9 * decrease)[0][0]])
    numbers = {
        "runs": args.runs,
        "seed": args.seed,
        "updates": config.updates,
        "trials_per_run": int(trials[-1]),
        "noise_std": config.noise_std,
        "cost_mean": mean.tolist(),
        "cost_std": stats.std(costs, 1).tolist(),
        "final_cost": stats.interval(costs[-1]).to_json(),
        "distance_after": stats.interval(after["distance"]).to_json(),
        "distance_gain_cm": stats.interval(100 * gain).to_json(),
        "distance_mean": distance.mean(1).tolist(),
        "distance_std": stats.std(distance, 1).tolist(),
        "trials": trials.tolist(),
        "trials_to_90pct_of_cost_decrease": reach90,
        "fraction_of_cost_decrease_at_30_trials": float((mean[0] - mean[at30]) / decrease),
        "seed_jump": before,
        "after_learning": after,
        "distance_gain": gain.tolist(),
        "frames_run": pick,
        "renderer": renderer,
        "task_build_s": build_s,
        "wall_time_s": wall,
        "learning_time_all_runs_s": res["seconds"],
        "learning_time_one_run_s": single,
        "threads": {"torch": torch.get_num_threads(), "mujoco": task.sim.nthread},
    }
    (out / "results.json").write_text(json.dumps(numbers, indent=1))
    n, hold = args.runs, task.hold_steps * task.dmp.dt
    rows = [
        (
            "cost: start → 30 trials → end",
            f"{mean[0]:.0f} → {mean[at30]:.0f} → {interval_cell(numbers['final_cost'], 4)}",
            "Figure 4b",
        ),
        (
            "convergence",
            f"{numbers['fraction_of_cost_decrease_at_30_trials']:.0%} of the cost "
            f"decrease after 30 trials, 90 % after {reach90}",
            PAPER_CONVERGENCE,
        ),
        (
            "jump distance: seed",
            f"{before['distance'][0]:.3f} m (front feet "
            f"{'across' if before['success'][0] else 'NOT across'})",
            "barely across",
        ),
        ("jump distance: after", f"{interval_cell(numbers['distance_after'])} m", "—"),
        (
            "more forward progress",
            f"{interval_cell(numbers['distance_gain_cm'], 2)} cm",
            PAPER_PROGRESS,
        ),
        ("front feet across, torso not in the gap", f"{sum(after['success'])}/{n}", "yes"),
        (
            "all four feet across",
            f"seed: {'yes' if before['all_across'][0] else 'no'}; after: "
            f"{sum(after['all_across'])}/{n}",
            PAPER_ACROSS,
        ),
        (
            "hind feet left hanging in the gap",
            f"{sum(1 for k in after['feet_in_gap'] if k)}/{n}",
            "no",
        ),
        (
            "time",
            f"{res['seconds']:.1f} s learning all {n} runs as a batch; one run alone "
            f"{single:.1f} s; {wall:.0f} s wall with evaluations",
            "—",
        ),
    ]
    lines = [
        "### Section 5.4: robot dog jumping a 14 cm gap (Figures 4b, 5)",
        "",
        f"PI², {n} runs × {trials[-1]} trials ({config.updates} updates: 10 roll-outs, then the "
        f"best 5 kept and 5 new), noise {config.noise_std:g}, seed {args.seed}; "
        "`python experiments/dog_jump.py`. Jump distance = nose x displacement, measured after "
        f"the 1 s movement and a {hold:.1f} s hold of its last pose; frames by {renderer}. "
        "Means with their 95 % bootstrap intervals over runs.",
        "",
        "| | this reproduction | paper |",
        "|---|---|---|",
        *(f"| {a} | {b} | {c} |" for a, b, c in rows),
        "",
    ]
    text = "\n".join(lines)
    (out / "results.md").write_text(text)
    print(text)

    board = TensorBoardLogger(args.tb)
    for u, step in enumerate(trials):
        scalars = {"charts/noiseless_cost": mean[u], "charts/jump_distance": distance[u].mean()}
        board.log_scalars(scalars, int(step))
    board.log_figure("learning_curve", learning_curves(curves, title="dog jump"), 0)
    board.log_figure("distance_curve", curve_figure(trials, distance, dist_label, task.gap), 0)
    board.log_figure("jumps", task.figure(labels), 0)
    for label, images in frames.items():
        board.log_image(f"frames/{label}", np.concatenate(list(images), axis=1), 0)
    board.log_text("results", text)
    board.close()
    task.close()
    print(f"wrote {out}/ and {args.tb}/ in {time.perf_counter() - start:.0f} s")


def sweep(args: argparse.Namespace) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    task = Dog()
    seed_distance = outcome(task, task.initial_theta()[None])["distance"][0]
    lines = [
        "### Noise sweep for the dog task",
        "",
        f"PI², {args.runs} runs × 100 trials per seed, seeds 0 and 1, the task's exploration (hip "
        f"flexion and knee during its window) at each noise std; "
        f"`python experiments/dog_jump.py --runs {args.runs} --sweep {args.sweep}`. Seed jump: "
        f"{seed_distance:.3f} m.",
        "",
        "| noise | seed | cost start → end | distance after (mean ± std) | worst run | runs better "
        "than the seed | front feet across | all four across |",
        "|---|---|---|---|---|---|---|---|",
    ]
    reliable = []
    for noise in (float(v) for v in args.sweep.split(",")):
        better = 0
        for seed in (0, 1):
            res = learn(task, args.runs, seed, noise, track=False)
            o = outcome(task, res["learner"].theta)
            d = np.asarray(o["distance"])
            c = res["costs"]
            lines.append(
                f"| {noise:g} | {seed} | {c[0].mean():.0f} → {c[-1].mean():.0f} ± "
                f"{float(stats.std(c[-1])):.0f} | {mean_std(d)} | {d.min():.3f} "
                f"| {int((d > seed_distance).sum())}/{args.runs} | {sum(o['success'])}/{args.runs} "
                f"| {sum(o['all_across'])}/{args.runs} |"
            )
            print(lines[-1], flush=True)
            better += int((d > seed_distance).sum())
        if better == 2 * args.runs:
            reliable.append(noise)
    largest = f"{max(reliable):g}" if reliable else "none"
    lines += [
        "",
        f"Largest noise at which every run of both seeds beat the seed jump: {largest}; the "
        f"task's `default_noise_std`: {Dog.default_noise_std:g}.",
    ]
    (out / "sweep.md").write_text("\n".join([*lines, ""]))
    task.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_job_flags(parser, {"runs": 30, "seed": 0})
    parser.add_argument("--noise-std", type=float, help="exploration std; default: the task's")
    add_out(parser, "experiments/results/dog")
    parser.add_argument("--tb", default="experiments/results/tb/dog", help="TensorBoard dir")
    parser.add_argument("--sweep", metavar="S1,S2,...", help="noise values to compare instead")
    args = parser.parse_args()
    if args.sweep:
        sweep(args)
    else:
        reproduce(args)


if __name__ == "__main__":
    main()
