"""Faults and bad input never lose what was learned, and a checkpoint never runs code.

SIGTERM and SIGKILL at seeded random moments of a checkpointing run, then a resume, give the θ of
an uninterrupted run; every bad path, flag and checkpoint is one line and a stated exit status.
"""

from __future__ import annotations

import os
import pickle
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from conftest import ROOT, run_train

from torchpi2.checkpoints import load_checkpoint
from torchpi2.jobs import TrainConfig, TrainingError
from torchpi2.logging import MemoryLogger
from torchpi2.rundir import new_run_dir
from torchpi2.training import train

JOB = ["--task", "viapoint", "--runs", "3", "--updates", "60", "--seed", "3", "--no-progress"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> torch.Tensor:
    """θ after the uninterrupted job."""
    tmp = tmp_path_factory.mktemp("reference")
    out = run_train(*JOB, "--save", str(tmp / "ck.pt"), "--logdir", str(tmp), cwd=tmp)
    assert out.returncode == 0, out.stderr
    return load_checkpoint(tmp / "ck.pt")["learner"]["theta"]


def interrupted_then_resumed(tmp: Path, how: signal.Signals, seed: int) -> torch.Tensor:
    """Kill the job at a seeded random moment after its first checkpoint, resume, return θ."""
    ck = tmp / "ck.pt"
    args = [sys.executable, str(ROOT / "train.py"), *JOB, "--save", str(ck), "--save-every", "1"]
    proc = subprocess.Popen(
        [*args, "--logdir", str(tmp)], cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 120
    while not ck.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(random.Random(seed).uniform(0.0, 0.4))
    proc.send_signal(how)
    _, err = proc.communicate(timeout=120)
    if how == signal.SIGTERM:
        assert proc.returncode in (143, 0), err.decode()  # 0: it had already finished
        assert b"Traceback" not in err
    state = load_checkpoint(ck)  # never a corrupt file
    updates = state["learner"]["updates"]
    if updates < 60:
        out = run_train("--resume", str(ck), "--save", str(ck), "--no-progress", cwd=tmp)
        assert out.returncode == 0, out.stderr
    return load_checkpoint(ck)["learner"]["theta"]


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL])
def test_killed_runs_resume_to_the_uninterrupted_theta(tmp_path, reference, how, seed):
    theta = interrupted_then_resumed(tmp_path, how, seed)
    assert torch.equal(theta, reference)


def test_sigterm_writes_checkpoint_and_summary_and_exits_143(tmp_path):
    ck = tmp_path / "ck.pt"
    args = [sys.executable, str(ROOT / "train.py"), "--updates", "100000", "--save", str(ck)]
    args += ["--save-every", "50", "--logdir", str(tmp_path), "--no-progress"]
    proc = subprocess.Popen(args, cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    while not ck.exists() and proc.poll() is None:
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert f"interrupted; checkpoint written to {ck}" in err
    state = load_checkpoint(ck)
    assert state["learner"]["updates"] >= 50
    (run_dir,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    assert (run_dir / "summary.json").is_file()


def test_ctrl_c_during_start_up_stops_cleanly(tmp_path):
    args = [sys.executable, str(ROOT / "train.py"), "--task", "dog", "--logdir", str(tmp_path)]
    proc = subprocess.Popen([*args, "--no-progress"], cwd=tmp_path, stderr=subprocess.PIPE)
    time.sleep(1.0)  # importing torch, MuJoCo, yourdfpy, building the task
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err.decode()
    assert b"interrupted" in err and b"Traceback" not in err


class Boom:
    """A pickle that runs a shell command when it is loaded."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_a_checkpoint_never_runs_code(tmp_path):
    marker, bad = tmp_path / "pwned", tmp_path / "bad.pt"
    torch.save({"config": Boom(marker), "learner": {}, "generator": None}, bad)
    assert not marker.exists()
    out = run_train("--resume", str(bad), "--no-progress", cwd=tmp_path)
    assert out.returncode == 1
    assert "refused: it holds objects other than tensors" in out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert not marker.exists()
    with bad.open("wb") as f:
        pickle.dump(Boom(marker), f)
    assert run_train("--resume", str(bad), "--no-progress", cwd=tmp_path).returncode == 1
    assert not marker.exists()


def test_resume_continues_the_annealing_schedule(tmp_path):
    base = dict(task="viapoint", anneal=True, logdir=str(tmp_path), progress=False)
    train(TrainConfig(updates=10, save=str(tmp_path / "ck.pt"), **base))  # σ: 10 → 1 over 10
    log = MemoryLogger()
    resumed = TrainConfig(updates=20, resume=str(tmp_path / "ck.pt"), logdir=str(tmp_path))
    train(resumed, logger=log)
    stds = dict(log.scalars["charts/noise_std"])
    assert sorted(stds) == list(range(11, 21))
    assert all(std == pytest.approx(1.0) for std in stds.values())  # held at 10 %, no jump
    assert load_checkpoint(tmp_path / "ck.pt")["learner"]["anneal_updates"] == 10


def test_two_runs_in_the_same_second_get_two_directories(tmp_path):
    config = TrainConfig(logdir=str(tmp_path))
    assert len({new_run_dir(config) for _ in range(5)}) == 5


@pytest.mark.parametrize(
    ("args", "message", "status"),
    [
        (["--seed", "99999999999999999999999"], "--seed: must be an integer in [0, 2^63)", 2),
        (["--seed", "-1"], "--seed: must be an integer in [0, 2^63)", 2),
        (["--rollouts", "1"], "--rollouts: must be at least 2, got 1", 2),
        (["--noise-std", "abc"], "--noise-std: must be a positive number, got 'abc'", 2),
        (["--save-every", "0"], "--save-every: must be a positive integer, got 0", 2),
        (["--runs", "1000000", "--task", "arm", "--dof", "50"], "one update needs about", 1),
        (["--save", "FILE/ck.pt"], "is a file, not a folder", 1),
        (["--save", "."], "--save '.' is a folder, not a file", 1),
        (["--logdir", "FILE"], "--logdir 'FILE' is a file, not a folder", 1),
        (["--logdir", "FILE/runs"], "is a file, not a folder", 1),
        (["--resume", "."], "checkpoint '.' is not a file", 1),
        (["--resume", "missing.pt"], "checkpoint 'missing.pt' not found", 1),
    ],
)
def test_bad_input_is_one_line_before_any_work(tmp_path, args, message, status):
    (tmp_path / "FILE").write_text("a file")
    out = run_train(*args, "--no-progress", cwd=tmp_path)
    assert out.returncode == status, out.stderr
    assert message in out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "runs").exists()  # nothing was started


def test_resume_refuses_flags_that_contradict_the_checkpoint(tmp_path):
    first, later = tmp_path / "first", tmp_path / "later"
    first.mkdir(), later.mkdir()
    ck = tmp_path / "ck.pt"
    out = run_train("--updates", "3", "--save", str(ck), "--no-progress", cwd=first)
    assert out.returncode == 0, out.stderr
    out = run_train("--resume", str(ck), "--task", "arm", "--noise-std", "3", cwd=later)
    assert out.returncode == 1
    clash = "cannot change --task arm (checkpoint: viapoint); --noise-std 3.0 (checkpoint: 10.0)"
    assert clash in out.stderr
    out = run_train("--resume", str(ck), "--updates", "5", "--no-progress", cwd=later)
    assert out.returncode == 0, out.stderr
    # The run directory is the command line's (--logdir, default runs), never the checkpoint's.
    assert "(tensorboard --logdir runs)" in out.stdout
    assert len(list((first / "runs").iterdir())) == 1 and len(list((later / "runs").iterdir())) == 1
    assert load_checkpoint(ck)["learner"]["updates"] == 5  # still written to the resumed file


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_save_into_a_read_only_folder_is_refused_before_training(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    with pytest.raises(TrainingError, match="is not writable"):
        train(TrainConfig(save=str(locked / "ck.pt"), logdir=str(tmp_path), progress=False))
