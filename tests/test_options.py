"""Options declared beside their classes: the flags, ``--help``, the flag reference and the checks
of a config's task and learner options all come from the declarations."""

from __future__ import annotations

import ast
import importlib.util
import re
from pathlib import Path

import pytest
from conftest import python_prints

from torchpi2.cli import config_from_args, parser
from torchpi2.config import declarations
from torchpi2.jobs import TrainConfig, TrainingError, fill_defaults

ROOT = Path(__file__).resolve().parents[1]


def every_declaration():
    """(kind, option name, [(owner, declaration)]) of every declared option."""
    return [
        (kind, name, owners)
        for kind in ("task", "learner")
        for name, owners in declarations(kind).items()
    ]


def test_the_declarations_are_the_expected_flags():
    names = {name for _, name, _ in every_declaration()}
    assert names == {
        "dof", "urdf", "ee", "via", "via_time", "start_joints", "goal_joints", "goal_xyz",
        "limit_weight", "env", "env_seed", "workers", "fisher",
    }  # fmt: skip
    assert [owner for owner, _ in declarations("task")["via"]] == ["arm", "viapoint"]


def test_help_lists_each_option_once_with_each_declarers_help(monkeypatch):
    monkeypatch.setenv("COLUMNS", "10000")  # one line per flag: no wrapping to compare
    text = parser().format_help()
    entries = [" ".join(e.split()) for e in re.split(r"\n(?=  -)|\n\n", text)]
    for _, name, owners in every_declaration():
        flag = "--" + name.replace("_", "-")
        (entry,) = [e for e in entries if e.startswith(f"{flag} ")]
        for owner, option in owners:
            assert option.help in entry and owner in entry, (flag, owner)
    assert "options of task arm:" in text and "options of learner enac:" in text
    assert "options of tasks arm, viapoint:" in text  # --via and --via-time


def test_a_shared_flag_is_parsed_with_the_chosen_tasks_declaration():
    assert config_from_args(["--via", "0.3"]).task_options == {"via": 0.3}
    arm = config_from_args(["--task", "arm", "--via", "0.3,0.4,0.5", "--dof", "10"])
    assert arm.task_options == {"via": (0.3, 0.4, 0.5), "dof": 10}
    assert config_from_args(["--learner", "enac", "--fisher", "full"]).learner_options == {
        "fisher": "full"
    }


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--task", "reach", "--dof", "3"],
            "--dof: task 'reach' has no such option (arm takes it)",
        ),
        (["--via", "1"], "--via: task 'reach' has no such option (arm, viapoint take it)"),
        (["--workers", "2"], "--workers: task 'reach' has no such option (gym takes it)"),
        (["--fisher", "full"], "--fisher: learner 'pi2' has no such option (enac takes it)"),
        (["--task", "arm", "--via", "1"], "argument --via: expected 2 or 3 numbers, got 1: '1'"),
        (["--task", "arm", "--dof", "0"], "argument --dof: must be a positive integer, got 0"),
    ],
)
def test_an_option_the_task_lacks_is_one_line_before_any_work(capsys, argv, message):
    if "--task" not in argv and "--fisher" not in argv:
        argv = ["--task", "reach", *argv]
    with pytest.raises(SystemExit) as exit:
        config_from_args(argv)
    assert exit.value.code == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == f"train.py: error: {message} (see --help)"


@pytest.mark.parametrize(
    ("task_options", "learner_options", "message"),
    [
        ({"dof": 3}, {}, "--dof: task 'viapoint' has no such option (arm takes it)"),
        ({"via": (1.0, 2.0)}, {}, "--via: must be float, got (1.0, 2.0)"),
        ({"via_time": 0}, {}, "--via-time: must be a positive number, got 0"),
        ({"bogus": 1}, {}, "task 'viapoint' has no option 'bogus'"),
        ({}, {"fisher": "full"}, "--fisher: learner 'pi2' has no such option (enac takes it)"),
    ],
)
def test_the_python_api_checks_options_as_the_command_line_does(
    task_options, learner_options, message
):
    config = TrainConfig(task_options=task_options, learner_options=learner_options)
    with pytest.raises(TrainingError) as err:
        fill_defaults(config)
    assert str(err.value) == message


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"task": "nope"}, "unknown task 'nope'; choose from arm, dog, gym, reach, viapoint"),
        ({"learner": "pi3"}, "unknown learner 'pi3'; choose from pi2, reinforce, gpomdp, enac, "),
        ({"runs": 2.0}, "--runs: must be a positive integer, got 2.0"),
        ({"updates": 0}, "--updates: must be a positive integer, got 0"),
        ({"dtype": "float16"}, "--dtype: unknown value 'float16'; choose from float64, float32"),
    ],
)
def test_the_python_api_checks_the_job_fields_by_their_declarations(fields, message):
    with pytest.raises(TrainingError) as err:
        fill_defaults(TrainConfig(**fields))
    assert str(err.value).startswith(message)


def test_a_constructor_keyword_that_is_no_flag_still_passes():
    config = fill_defaults(TrainConfig(task_options={"n_basis": 5}))
    assert config.task_options["n_basis"] == 5


def test_the_flag_table_lists_every_declared_option_with_its_help_and_default():
    spec = importlib.util.spec_from_file_location("hooks", ROOT / "docs" / "hooks.py")
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)
    rows = hooks.flag_table().splitlines()
    for _, name, owners in every_declaration():
        flag = "--" + name.replace("_", "-")
        (row,) = [row for row in rows if row.startswith(f"| `{flag}`")]
        for owner, option in owners:
            assert option.help.replace("|", "\\|") in row and owner in row, (flag, owner)
    (via_time,) = [row for row in rows if row.startswith("| `--via-time`")]
    assert "arm, viapoint: when to pass through G, seconds (default: 0.3)" in via_time
    (fisher,) = [row for row in rows if row.startswith("| `--fisher`")]
    assert "(default: block)" in fisher


def test_a_run_of_one_task_imports_no_other_task():
    code = (
        "import sys; from torchpi2.cli import config_from_args; "
        "config_from_args(['--task', 'reach', '--seed', '1']); "
        "print(sorted(m for m in sys.modules if m.startswith('torchpi2.tasks.')))"
    )
    out = python_prints(code)
    assert out.strip() == "['torchpi2.tasks.base', 'torchpi2.tasks.point']"


def test_every_flag_of_the_experiments_and_scripts_says_what_it_does():
    missing = []
    for path in sorted([*ROOT.glob("experiments/*.py"), *ROOT.glob("scripts/*.py")]):
        for node in ast.walk(ast.parse(path.read_text())):
            flag_call = (
                isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "add_argument"
            )
            if flag_call and "help" not in {k.arg for k in node.keywords}:
                names = [a.value for a in node.args if isinstance(a, ast.Constant)]
                missing.append(f"{path.relative_to(ROOT)}:{node.lineno} {names}")
    assert not missing, missing
