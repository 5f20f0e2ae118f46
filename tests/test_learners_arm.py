"""Every learner lowers the 10-DOF arm's cost within a stated budget, with its tuned defaults.

The budget: 300 updates of 15 roll-outs (4500 roll-outs per run) bring every one of 3 seeded
runs 100× below its initial noiseless cost (6e6). Measured with seed 0, updates until a run is
first 100× lower: PI² 187-197 (the slowest: its long plateau before the via-point is reached,
see experiments/results/arm_10_curves_log.png), REINFORCE and GPOMDP 18-21, eNAC 43-53; after
300 updates every run is 750-2000× lower. About 2 s per learner.
"""

from __future__ import annotations

import json
import warnings

import pytest
import torch

from torchpi2.defaults import TunedRowWarning, case, table, tuned
from torchpi2.jobs import TrainConfig, build, fill_defaults

DOF = 10
RUNS = 3
UPDATES = 300
FACTOR = 100.0
LEARNERS = ("pi2", "reinforce", "gpomdp", "enac")


def learn(name: str, dof: int = DOF) -> tuple[torch.Tensor, TrainConfig]:
    """Noiseless costs ``[UPDATES + 1, RUNS]`` of ``name`` on the ``dof``-DOF arm, built as
    ``train.py --task arm --dof {dof}`` builds it (tuned defaults, seed 0)."""
    job = build(
        TrainConfig(
            task="arm",
            learner=name,
            runs=RUNS,
            updates=UPDATES,
            rollouts=15,
            seed=0,
            task_options={"dof": dof},
        )
    )
    return job.learn().costs, job.config


@pytest.mark.parametrize("name", LEARNERS)
def test_every_learner_lowers_the_10_dof_cost(name: str) -> None:
    costs, _ = learn(name)
    assert bool(torch.isfinite(costs).all())
    ratio = costs[-1] / costs[0]
    assert bool((ratio < 1 / FACTOR).all()), (
        f"{name}: final / initial cost per run {ratio.tolist()} after {UPDATES} updates, "
        f"budget {1 / FACTOR:g}"
    )


def test_tuned_rows_per_dof() -> None:
    """Every learner has a row per tuned d; PI²'s rows are one setting for every d, and it
    reaches the job; a d without a row gets the nearest tuned d's, announced."""
    for name in ("reinforce", "gpomdp", "enac"):
        for dof in (2, 10, 50):
            row = tuned(name, "arm", dof)
            assert row["noise_std"] > 0 and row["learning_rate"] > 0
    rows = [
        json.dumps(table()[case("arm", d)]["pi2"]["final"], sort_keys=True) for d in (2, 10, 50)
    ]
    assert len(set(rows)) == 1
    row = tuned("pi2", "arm", 2)
    for dof in (2, 10, 50):
        config = fill_defaults(TrainConfig(task="arm", learner="pi2", task_options={"dof": dof}))
        assert config.noise_std == row["noise_std"] and config.learning_rate is None
        assert config.anneal == row["anneal"] and config.reuse == row["reuse"]
        assert config.updates == row["updates"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert (
            fill_defaults(TrainConfig(task="arm", learner="enac")).noise_std
            == tuned("enac", "arm", 2)["noise_std"]
        )  # the paper's 2-DOF arm by default, no warning
    panda = TrainConfig(
        task="arm",
        learner="enac",
        task_options={"urdf": "panda_like_7.urdf", "ee": "panda_hand", "via": (0.3, 0.3, 0.5)},
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        config = fill_defaults(panda)  # checking values says nothing; building the job does
    with pytest.warns(TunedRowWarning, match="no tuned enac row for the 7-DOF arm: using the 10"):
        build(panda)
    assert config.learning_rate == tuned("enac", "arm", 10)["learning_rate"]
