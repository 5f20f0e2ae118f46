"""train.py, torchpi2.jobs and torchpi2.training: outputs, checkpoints, resume, bad input."""

import json
from pathlib import Path

import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from torchpi2.jobs import TrainConfig, TrainingError
from torchpi2.logging import MemoryLogger
from torchpi2.training import train

ROOT = Path(__file__).resolve().parents[1]


def test_cli_smoke_run_writes_tensorboard_and_summary(tmp_path, train_cli):
    out = train_cli(
        "--task",
        "reach",
        "--updates",
        "6",
        "--runs",
        "2",
        "--logdir",
        str(tmp_path),
        "--plot-every",
        "3",
        "--no-progress",
    )
    assert out.returncode == 0, out.stderr
    assert "pi2 on reach: cost" in out.stdout
    (run_dir,) = tmp_path.iterdir()
    assert run_dir.name.startswith("reach__pi2__0__")
    summary = json.loads((run_dir / "summary.json").read_text())
    assert len(summary["costs"]) == 7 and summary["total_rollouts"] == [15 * i for i in range(7)]
    assert summary["final_cost"] < summary["initial_cost"]
    assert summary["wall_time_s"] > 0
    events = EventAccumulator(str(run_dir), size_guidance={"images": 0})
    events.Reload()
    tags = events.Tags()
    noiseless = events.Scalars("charts/noiseless_cost")
    assert [e.step for e in noiseless] == [0, 1, 2, 3, 4, 5, 6]  # the curve starts at θ₀
    assert noiseless[0].value == pytest.approx(summary["initial_cost"], rel=1e-5)
    assert noiseless[-1].value == pytest.approx(summary["final_cost"], rel=1e-5)
    for tag in (
        "charts/rollout_cost_mean",
        "charts/rollout_cost_min",
        "charts/rollout_cost_max",
        "charts/noise_std",
        "time/rollouts_per_s",
    ):
        assert tag in tags["scalars"]
    assert "trajectories" not in tags["images"]  # two panels: one tag each, no combined image
    assert "hyperparameters/text_summary" in tags["tensors"]
    log10 = events.Scalars("charts/log10_noiseless_cost")  # six decades: a log view too
    assert log10[-1].value == pytest.approx(float(torch.tensor(noiseless[-1].value).log10()))
    assert "charts/log10_rollout_cost_mean" in tags["scalars"]
    for panel in ("trajectories/0_position", "trajectories/1_velocity"):  # one panel per tag
        assert [e.step for e in events.Images(panel)] == [0, 3, 6]


def test_default_run_is_pi2_on_viapoint(tmp_path):
    result = train(TrainConfig(logdir=str(tmp_path), progress=False, updates=3))
    assert (result["task"], result["learner"]) == ("viapoint", "pi2")
    assert result["config"]["noise_std"] == 10.0 and result["config"]["rollouts"] == 15  # tuned


def test_resume_equals_uninterrupted(tmp_path):
    # No annealing: its schedule spans the first run's updates (a resume holds it at 10 %).
    base = dict(
        task="viapoint", runs=2, seed=4, reuse=3, anneal=False, logdir=str(tmp_path), progress=False
    )
    full = train(TrainConfig(updates=8, save=str(tmp_path / "full.pt"), **base))
    train(TrainConfig(updates=3, save=str(tmp_path / "part.pt"), **base))
    resumed = train(TrainConfig(updates=8, resume=str(tmp_path / "part.pt"), logdir=str(tmp_path)))
    a = torch.load(tmp_path / "full.pt", weights_only=False)["learner"]["theta"]
    b = torch.load(tmp_path / "part.pt", weights_only=False)["learner"]["theta"]
    assert torch.equal(a, b)
    assert resumed["costs"] == full["costs"] and resumed["total_rollouts"] == full["total_rollouts"]


class InterruptAt(MemoryLogger):
    def __init__(self, step):
        super().__init__()
        self.step = step

    def log_scalars(self, scalars, step):
        super().log_scalars(scalars, step)
        if step == self.step:
            raise KeyboardInterrupt


def test_interrupted_run_resumes_to_the_same_theta(tmp_path):
    base = dict(task="reach", seed=2, logdir=str(tmp_path), progress=False)
    train(TrainConfig(updates=6, save=str(tmp_path / "full.pt"), **base))
    with pytest.raises(KeyboardInterrupt):
        train(TrainConfig(updates=6, save=str(tmp_path / "cut.pt"), **base), logger=InterruptAt(2))
    assert torch.load(tmp_path / "cut.pt", weights_only=False)["learner"]["updates"] == 2
    train(TrainConfig(updates=6, resume=str(tmp_path / "cut.pt"), logdir=str(tmp_path)))
    a = torch.load(tmp_path / "full.pt", weights_only=False)["learner"]["theta"]
    b = torch.load(tmp_path / "cut.pt", weights_only=False)["learner"]["theta"]
    assert torch.equal(a, b)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--task", "bogus"], "invalid choice: 'bogus' (choose from "),
        (["--learner", "sgd"], "invalid choice: 'sgd'"),
        (["--noise-std", "0"], "--noise-std: must be a positive number, got 0"),
        (["--noise-std", "-3"], "--noise-std: must be a positive number"),
        (["--rollouts", "1"], "--rollouts: must be at least 2, got 1"),
        (["--updates", "0"], "--updates: must be a positive integer, got 0"),
        (["--device", "cuda:7"], "CUDA is not available"),
        (["--resume", "missing.pt"], "checkpoint 'missing.pt' not found"),
        (
            ["--task", "reach", "--dof", "3"],
            "--dof: task 'reach' has no such option (arm takes it)",
        ),
        (["--fisher", "full"], "--fisher: learner 'pi2' has no such option (enac takes it)"),
        (["--task", "reach", "--learner", "power"], "'power' needs a task whose reward"),
        (["--task", "dog", "--learner", "gpomdp"], "no tuned learning rate for gpomdp on dog"),
        (["--learner", "enac", "--rollouts", "5"], "enac needs at least 11 roll-outs"),
        (["--dtype", "float16"], "invalid choice: 'float16'"),
        (["--init-std", "-1"], "--init-std: must be zero or a positive number, got -1"),
        (["--reuse", "15"], "reuse must be in [0, rollouts), got 15 with rollouts=15"),
    ],
)
def test_bad_flags_give_one_clear_error(tmp_path, args, message, train_cli):
    out = train_cli(*args, "--logdir", str(tmp_path), "--no-progress", cwd=tmp_path)
    assert out.returncode != 0
    assert message in out.stderr
    assert "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) <= 3


def test_unreadable_checkpoint(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_text("not a checkpoint")
    with pytest.raises(TrainingError, match="is not a torchpi2 checkpoint"):
        train(TrainConfig(resume=str(bad), progress=False))


def test_nan_cost_stops_with_checkpoint_of_last_good_theta(tmp_path, monkeypatch):
    from torchpi2.tasks.point import ViaPoint

    calls = {"n": 0}
    original = ViaPoint.cost

    def cost(self, rollout):
        q = original(self, rollout)
        if q.shape[-2] > 1:  # an exploration batch, not the noiseless evaluation
            calls["n"] += 1
            if calls["n"] == 3:
                q = q.clone()
                q[0, 2, 5] = float("nan")
        return q

    monkeypatch.setattr(ViaPoint, "cost", cost)
    with pytest.raises(
        TrainingError, match=r"update 3 failed: cost of roll-out 2 \(run 0\) is nan at time step 5"
    ):
        train(
            TrainConfig(
                updates=5, save=str(tmp_path / "ck.pt"), logdir=str(tmp_path), progress=False
            )
        )
    state = torch.load(tmp_path / "ck.pt", weights_only=False)
    assert state["learner"]["updates"] == 2
    (run_dir,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    assert len(json.loads((run_dir / "summary.json").read_text())["costs"]) == 3


def test_float32_constant_exploration_annealed_run(tmp_path, train_cli):
    out = train_cli(
        "--dtype", "float32", "--exploration", "constant", "--anneal", "--init-std", "0",
        "--updates", "20", "--logdir", str(tmp_path), "--no-progress",
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    (run_dir,) = tmp_path.iterdir()
    summary = json.loads((run_dir / "summary.json").read_text())
    config = summary["config"]
    assert (config["dtype"], config["exploration"], config["anneal"]) == (
        "float32",
        "constant",
        True,
    )
    assert summary["final_cost"] < 0.9 * summary["initial_cost"]
    events = EventAccumulator(str(run_dir))
    events.Reload()
    stds = [e.value for e in events.Scalars("charts/noise_std")]
    # Linear from the tuned 10 towards 0 over the 20 updates, floored at 10 %.
    assert stds[0] == pytest.approx(10.0) and stds[10] == pytest.approx(5.0)
    assert stds[-1] == pytest.approx(1.0)


def test_hparams_booleans_are_logged_as_text(tmp_path):
    from tensorboard.backend.event_processing.event_file_loader import EventFileLoader
    from tensorboard.plugins.hparams.plugin_data_pb2 import HParamsPluginData

    from torchpi2.logging import TensorBoardLogger

    board = TensorBoardLogger(tmp_path)
    board.log_hparams({"anneal": True, "progress": False, "noise_std": 10.0, "runs": 2}, {})
    board.close()
    (events,) = tmp_path.glob("events.out.tfevents.*")
    (start,) = [
        HParamsPluginData.FromString(v.metadata.plugin_data.content).session_start_info
        for event in EventFileLoader(str(events)).Load()
        for v in event.summary.value
        if v.tag == "_hparams_/session_start_info"
    ]
    seen = {name: value.WhichOneof("kind") for name, value in start.hparams.items()}
    assert seen == {
        "anneal": "string_value",
        "progress": "string_value",
        "0.2.noise_std": "number_value",  # a headline one: sorted first (see log_hparams)
        "runs": "number_value",
    }
    assert start.hparams["anneal"].string_value == "True"
