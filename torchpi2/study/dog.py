"""Learning the robot-dog jump (Section 5.4) and measuring its outcome: what
``experiments/dog_jump.py``, ``adaptive.py`` and ``dog_candidates.py`` share."""

from __future__ import annotations

import numpy as np
import torch

from torchpi2.jobs import TrainConfig, build
from torchpi2.learners import Callback, History, Learner
from torchpi2.report import curve
from torchpi2.tasks.dog import Dog


class TrackDistance(Callback):
    """The jump distance of the noiseless θ after every update, ``[R]`` arrays."""

    def __init__(self, task: Dog, learner: Learner) -> None:
        self.task = task
        self.distance = [task.evaluate_theta(learner.theta)["distance"].numpy()]

    def after_update(self, learner: Learner, metrics: dict, history: History) -> None:
        self.distance.append(self.task.evaluate_theta(learner.theta)["distance"].numpy())


def learn(
    task: Dog,
    runs: int,
    seed: int,
    noise_std: float | None,
    track: bool = True,
    exploration: str | None = None,
    algorithm: str = "pi2",
    updates: int | None = None,
) -> dict:
    """``runs`` runs of the learner ``algorithm`` (PI²) with its defaults, learned as one batch
    (``exploration``, ``updates``: the :class:`~torchpi2.jobs.TrainConfig` fields; None: the
    learner's and the task's).

    Returns the config, the learner, noiseless costs ``[U + 1, R]``, trials after each update
    ``[U + 1]``, with ``track`` the jump distance of the noiseless θ ``[U + 1, R]``, and the time
    spent in the updates (ask, roll-outs, tell, noiseless evaluation) in seconds.
    """
    config = TrainConfig(
        task="dog",
        learner=algorithm,
        runs=runs,
        seed=seed,
        noise_std=noise_std,
        exploration=exploration,
        updates=updates,
    )
    job = build(config, task=task)
    tracker = TrackDistance(task, job.learner) if track else None
    history = job.learn(callbacks=[tracker] if tracker else ())
    if history.failure is not None:
        raise RuntimeError(history.failure)
    trials, costs = curve(history)
    return {
        "config": job.config,
        "learner": job.learner,
        "costs": costs,
        "trials": trials,
        "distance": np.array(tracker.distance if tracker else []),
        "seconds": history.wall_time_s,
    }


def outcome(task: Dog, theta: torch.Tensor) -> dict[str, list]:
    """Jump outcome of ``theta [R, d, p]``: lists over runs."""
    o = task.evaluate_theta(theta)
    keys = ("distance", "success", "all_across", "feet_in_gap")
    return {k: o[k].tolist() for k in keys}
