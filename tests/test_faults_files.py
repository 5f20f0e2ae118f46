"""Output files: parents made, only regular files or new paths written, an existing checkpoint
kept unless resumed or overwritten, concurrent writers stopped by a lock with the PID."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys

import pytest
import torch
from conftest import ROOT

from torchpi2.checkpoints import PathError, RunLock, load_checkpoint, write_atomic
from torchpi2.jobs import TrainConfig, TrainingError
from torchpi2.logging import MemoryLogger
from torchpi2.training import train


def job(tmp_path, **kw) -> TrainConfig:
    return TrainConfig(**{"updates": 2, "logdir": str(tmp_path / "runs"), "progress": False, **kw})


def test_missing_parent_folders_of_save_are_made(tmp_path):
    ck = tmp_path / "new" / "sub" / "ck.pt"
    train(job(tmp_path, save=str(ck)))
    assert load_checkpoint(ck)["learner"]["updates"] == 2
    assert not ck.with_name("ck.pt.lock").exists()  # the lock goes with the run


def test_save_through_a_symlink_is_refused_and_its_target_untouched(tmp_path):
    target, link = tmp_path / "target.txt", tmp_path / "ck.pt"
    target.write_text("precious")
    link.symlink_to(target)
    with pytest.raises(TrainingError, match="is a symbolic link"):
        train(job(tmp_path, save=str(link), overwrite=True))
    assert target.read_text() == "precious" and link.is_symlink()
    assert not (tmp_path / "runs").exists()  # refused before any work


def test_save_onto_a_fifo_or_device_is_refused(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(TrainingError, match="is a FIFO, not a file"):
        train(job(tmp_path, save=str(fifo), overwrite=True))
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    node = tmp_path / "null"
    try:
        os.mknod(node, stat.S_IFCHR | 0o600, os.makedev(1, 3))  # a private /dev/null
    except (PermissionError, OSError):
        pytest.skip("cannot make a device node here")
    with pytest.raises(TrainingError, match="is a device, not a file"):
        train(job(tmp_path, save=str(node), overwrite=True))
    assert stat.S_ISCHR(os.lstat(node).st_mode)


def test_save_onto_the_runs_urdf_is_refused(tmp_path):
    urdf = tmp_path / "arm.urdf"
    shutil.copy(ROOT / "urdf" / "planar_arm_2.urdf", urdf)
    before = urdf.read_bytes()
    with pytest.raises(TrainingError, match="is the run's input --urdf"):
        train(
            job(
                tmp_path,
                task="arm",
                task_options={"urdf": str(urdf)},
                save=str(urdf),
                overwrite=True,
            )
        )
    assert urdf.read_bytes() == before


def test_an_existing_checkpoint_is_replaced_only_by_resume_or_overwrite(tmp_path):
    ck = tmp_path / "ck.pt"
    train(job(tmp_path, save=str(ck), seed=1))
    theta = load_checkpoint(ck)["learner"]["theta"]
    with pytest.raises(TrainingError, match=r"exists; --resume .* continues its run, --overwrite"):
        train(job(tmp_path, save=str(ck), seed=2))
    assert torch.equal(load_checkpoint(ck)["learner"]["theta"], theta)
    train(job(tmp_path, save=str(ck), seed=2, overwrite=True))
    assert not torch.equal(load_checkpoint(ck)["learner"]["theta"], theta)
    train(TrainConfig(resume=str(ck), updates=3, logdir=str(tmp_path / "runs"), progress=False))
    assert load_checkpoint(ck)["learner"]["updates"] == 3


def test_resume_without_save_keeps_writing_the_resumed_file_even_when_interrupted(tmp_path):
    ck = tmp_path / "ck.pt"
    train(job(tmp_path, save=str(ck)))

    class InterruptAt(MemoryLogger):
        def log_scalars(self, scalars, step):
            super().log_scalars(scalars, step)
            if step == 4:
                raise KeyboardInterrupt

    resumed = TrainConfig(resume=str(ck), updates=50, logdir=str(tmp_path / "runs"))
    with pytest.raises(KeyboardInterrupt) as info:
        train(resumed, logger=InterruptAt())
    assert info.value.saved_to == str(ck)
    assert load_checkpoint(ck)["learner"]["updates"] == 4


def test_a_second_writer_is_stopped_by_the_lock_and_a_stale_lock_is_taken_over(tmp_path):
    ck = tmp_path / "ck.pt"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / "ck.pt.lock").write_text(f"{sleeper.pid}\n")
        with pytest.raises(
            TrainingError, match=f"being written by another run \\(PID {sleeper.pid}"
        ):
            train(job(tmp_path, save=str(ck)))
        assert not ck.exists()
    finally:
        sleeper.kill()
        sleeper.wait()
    # Its process is gone now (as after SIGKILL): the lock is stale and taken over.
    train(job(tmp_path, save=str(ck)))
    assert ck.exists() and not (tmp_path / "ck.pt.lock").exists()


def test_the_lock_holds_this_pid_and_only_its_holder_removes_it(tmp_path):
    lock = RunLock(tmp_path / "ck.pt", "--save")
    lock.acquire()
    assert (tmp_path / "ck.pt.lock").read_text().split() == [str(os.getpid())]
    with pytest.raises(PathError, match=f"PID {os.getpid()}"):
        RunLock(tmp_path / "ck.pt", "--save").acquire()
    lock.release()
    assert not (tmp_path / "ck.pt.lock").exists()


def test_a_path_made_a_symlink_during_the_run_is_not_written_through(tmp_path):
    target, path = tmp_path / "target", tmp_path / "out.json"
    target.write_text("keep")
    path.symlink_to(target)
    with pytest.raises(PathError, match="symbolic link"):
        write_atomic(path, lambda f: f.write(b"new"))
    assert target.read_text() == "keep"
    assert {p.name for p in tmp_path.iterdir()} == {"target", "out.json"}  # no temporary left


@pytest.mark.parametrize("flag", ["save", "logdir"])
def test_names_too_long_for_the_file_system_are_one_line_before_work(tmp_path, flag):
    long = str(tmp_path / ("x" * 300))
    with pytest.raises(TrainingError, match="has 300 characters, more than the"):
        train(job(tmp_path, **{flag: long}))
    assert not (tmp_path / "runs").exists()
