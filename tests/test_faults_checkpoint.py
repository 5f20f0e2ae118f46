"""A checkpoint decides nothing but the learning state: no paths, every field type-checked and
every tensor's size checked before use, an old format named, and resume's flags as given."""

from __future__ import annotations

import dataclasses
import pickle
import time

import pytest
import torch

from torchpi2.checkpoints import load_checkpoint
from torchpi2.jobs import TrainConfig, TrainingError
from torchpi2.training import train


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> dict:
    """The state of a 2-update checkpoint of the default job."""
    tmp = tmp_path_factory.mktemp("saved")
    train(TrainConfig(updates=2, seed=3, save=str(tmp / "ck.pt"), logdir=str(tmp), progress=False))
    return torch.load(tmp / "ck.pt", weights_only=True)


def resume(tmp_path, state: dict, **kw) -> dict:
    """Write ``state`` as a checkpoint and resume it to 3 updates in ``tmp_path``."""
    ck = tmp_path / "ck.pt"
    torch.save(state, ck)
    config = dict(resume=str(ck), updates=3, logdir=str(tmp_path / "runs"), progress=False)
    return train(TrainConfig(**{**config, **kw}))


def one_line(err: pytest.ExceptionInfo) -> str:
    message = str(err.value)
    assert "\n" not in message
    return message


def test_a_checkpoint_holds_no_path_that_decides_where_files_go(tmp_path, saved):
    assert "run_dir" not in saved
    elsewhere = tmp_path / "elsewhere"
    config = {**saved["config"], "logdir": str(elsewhere), "save": str(elsewhere / "ck.pt")}
    result = resume(tmp_path, {**saved, "config": config, "run_dir": str(elsewhere)})
    assert not elsewhere.exists()  # the command line's --logdir, and the resumed file
    assert result["run_dir"].startswith(str(tmp_path / "runs"))
    assert load_checkpoint(tmp_path / "ck.pt")["learner"]["updates"] == 3


def test_an_old_format_is_named_with_both_versions(tmp_path, saved):
    old = {key: value for key, value in saved.items() if key != "version"}
    with pytest.raises(TrainingError) as err:
        resume(tmp_path, {**old, "run_dir": "runs/x"})
    assert "has format 1; this torchpi2 reads format 3 only" in one_line(err)


def test_a_format_2_checkpoint_with_the_options_as_settings_is_refused(tmp_path, saved):
    config = {**saved["config"], "dof": None, "fisher": None}  # format 2 had them as settings
    del config["task_options"], config["learner_options"]
    with pytest.raises(TrainingError) as err:
        resume(tmp_path, {**saved, "version": 2, "config": config})
    assert "has format 2; this torchpi2 reads format 3 only" in one_line(err)
    assert not (tmp_path / "runs").exists()


def test_an_expanded_tensor_is_refused_before_it_costs_memory(tmp_path, saved):
    history = {**saved["history"], "cost": torch.zeros(1).expand(10**7, 10**7)}
    start = time.perf_counter()
    with pytest.raises(TrainingError) as err:
        resume(tmp_path, {**saved, "history": history})
    assert time.perf_counter() - start < 10
    assert "refused: history.cost [10000000, 10000000] (4 bytes stored)" in one_line(err)


@pytest.mark.parametrize(
    ("where", "value", "message"),
    [
        ("config", ["not", "a", "dict"], "config must be a dict, got list"),
        ("config", {"bogus": 1}, "config has unknown settings bogus"),
        ("config", {"seed": "abc"}, "config seed must be"),
        ("config", {"runs": 2.5}, "config runs must be"),
        ("config", {"noise_std": -3.0}, "--noise-std: must be a positive number"),
        ("config", {"dof": 2}, "config has unknown settings dof"),
        (
            "config",
            {"task_options": {"dof": 2}},
            "config task_options: --dof: task 'viapoint' has no such option (arm takes it)",
        ),
        ("config", {"task_options": {"via": "x"}}, "task_options: --via: must be float, got 'x'"),
        ("config", {"task_options": {"via_time": -1.0}}, "--via-time: must be a positive number"),
        ("config", {"learner_options": {"bogus": 1}}, "learner 'pi2' has no option 'bogus'"),
        ("learner", {"theta": "x"}, "checkpoint theta is not a tensor"),
        ("learner", {"theta": torch.zeros(2, 1, 10, dtype=torch.float64)}, "theta is [2, 1, 10]"),
        ("learner", {"theta": torch.full((1, 1, 10), float("nan"))}, "theta is not finite"),
        ("learner", {"updates": -1}, "updates must be an integer >= 0, got -1"),
        ("learner", {"updates": "2"}, "updates must be an integer >= 0"),
        ("learner", {"kept": None}, "kept roll-outs missing"),
        ("learner", {"kept": [torch.zeros(1)] * 3}, "kept base is [1]"),
        ("generator", torch.zeros(3, dtype=torch.uint8), "generator state is [3]"),
        ("generator", "seed", "generator state is not a byte tensor"),
        ("history", {"cost": torch.zeros(9, 1)}, "history costs are [9, 1], not [3, 1]"),
        ("history", {"total_rollouts": [0, 1]}, "roll-outs are not a list of 3 counts"),
        ("history", {"wall_time_s": float("nan")}, "wall_time_s"),
        ("history", [], "history is not a dict"),
    ],
)
def test_every_field_is_checked_with_one_line(tmp_path, saved, where, value, message):
    if isinstance(value, dict) and isinstance(saved[where], dict):
        value = {**saved[where], **value}
    with pytest.raises(TrainingError) as err:
        resume(tmp_path, {**saved, where: value})
    assert message in one_line(err)
    assert not (tmp_path / "runs").exists()  # refused before the run started


def test_plain_pickle_and_empty_files_get_a_reason_and_no_advice_to_run_code(tmp_path):
    plain, empty = tmp_path / "plain.pt", tmp_path / "empty.pt"
    with plain.open("wb") as f:
        pickle.dump({"config": {}}, f)
    empty.write_bytes(b"")
    with pytest.raises(TrainingError) as err:
        train(TrainConfig(resume=str(plain), progress=False))
    assert "is not a torchpi2 checkpoint (not a file of torch.save" in one_line(err)
    assert "weights_only" not in str(err.value)
    with pytest.raises(TrainingError, match=r"checkpoint '.*empty.pt' is empty \(0 bytes\)"):
        train(TrainConfig(resume=str(empty), progress=False))


def test_resume_knows_which_flags_were_given_even_at_their_default(tmp_path, monkeypatch, capsys):
    from torchpi2.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["--updates", "2", "--seed", "3", "--save", "ck.pt", "--no-progress"]) == 0
    assert main(["--resume", "ck.pt", "--updates", "3", "--seed", "0"]) == 1
    err = capsys.readouterr().err
    assert "cannot change --seed 0 (checkpoint: 3)" in err and len(err.strip().splitlines()) == 1
    again = ["--resume", "ck.pt", "--updates", "3", "--seed", "3", "--no-progress"]
    assert main(again) == 0  # the checkpoint's own value is no contradiction


def test_resume_knows_which_task_options_were_given(tmp_path, monkeypatch, capsys):
    from torchpi2.cli import main

    monkeypatch.chdir(tmp_path)
    first = ["--updates", "2", "--via-time", "0.25", "--save", "ck.pt", "--no-progress"]
    assert main(first) == 0
    assert main(["--resume", "ck.pt", "--updates", "3", "--via-time", "0.3"]) == 1
    err = capsys.readouterr().err
    assert "cannot change --via-time 0.3 (checkpoint: 0.25)" in err
    assert len(err.strip().splitlines()) == 1
    assert main(["--resume", "ck.pt", "--updates", "3", "--via", "0.25", "--no-progress"]) == 0
    assert load_checkpoint(tmp_path / "ck.pt")["config"]["task_options"]["via_time"] == 0.25


def test_a_checkpoint_round_trips_the_task_options(tmp_path):
    from torchpi2.config import config_from_dict

    options = {"dof": 2, "via": (0.4, 0.5), "via_time": 0.25}
    config = TrainConfig(task="arm", updates=2, seed=1, task_options=options, progress=False)
    train(dataclasses.replace(config, save=str(tmp_path / "ck.pt"), logdir=str(tmp_path)))
    saved = config_from_dict(load_checkpoint(tmp_path / "ck.pt")["config"])
    assert saved.task_options == options and saved.learner_options == {}
    assert (saved.task, saved.updates, saved.seed) == ("arm", 2, 1)
