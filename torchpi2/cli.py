"""The command line of ``train.py`` (and ``python -m torchpi2``), derived from
:class:`~torchpi2.jobs.TrainConfig` and the options that tasks and learners declare: one flag per
field and per declared option, with its type, default, help text, choices and check, so
``--help``, the defaults and the checks cannot drift apart.

A run imports only its own task's module (the robot tasks load heavy libraries): the parser of a
command line holds the job's flags and the options of the task and learner it chooses
(:func:`chosen_parser`); ``--help`` and ``--resume`` (whose task is the checkpoint's) get every
option. A flag that another task or learner declares is refused in one line naming who takes it.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Callable, Iterable
from dataclasses import replace
from pathlib import Path
from typing import Any, NoReturn

from torchpi2.config import OWNERS, declarations, job_options, no_such_option
from torchpi2.jobs import TrainConfig, TrainingError
from torchpi2.learners import Callback, Learner
from torchpi2.options import Option, constructor_default, value_type


class Parser(argparse.ArgumentParser):
    """Reports a bad flag in one line instead of the whole usage block."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def argument_type(kind: Callable[[str], Any], check: Any) -> Callable[[str], Any]:
    """An argparse type: text → value of ``kind`` (a type, or an option's ``parse``), then
    ``check`` (a :class:`~torchpi2.options.Check` or ``None``), as one-line errors; text that is
    not a number is refused with the check's requirement (``must be a positive integer, got
    'abc'``)."""
    noun = getattr(check, "requirement", None) or {int: "an integer", float: "a number"}.get(kind)

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError as err:
            message = f"must be {noun}, got {text!r}" if noun else str(err)
            raise argparse.ArgumentTypeError(message) from None
        if check is not None:
            try:
                check(value)
            except ValueError as err:
                raise argparse.ArgumentTypeError(str(err)) from None
        return value

    return parse


def _converter(option: Option) -> Callable[[str], Any]:
    """The argparse type of ``option``: its ``parse`` or type, then its check."""
    return argument_type(option.parse or value_type(option.type), option.check)


def _any_of(converters: list[Callable[[str], Any]]) -> Callable[[str], Any]:
    """The argparse type of a flag that several classes declare: the first of ``converters``
    that takes the text (only ``--help`` and ``--resume`` parse with several)."""

    def parse(text: str) -> Any:
        errors = []
        for convert in converters:
            try:
                return convert(text)
            except argparse.ArgumentTypeError as err:
                errors.append(err)
        raise errors[0]

    return parse


def _add(
    group: Any, option: Option, default: Any, dest: str, parse: Callable[[str], Any] | None = None
) -> None:
    """Add the flag of ``option`` to ``group`` (a parser or argument group)."""
    kind, text = value_type(option.type), option.help.replace("%", "%%")
    if kind is bool and default is None:
        action = argparse.BooleanOptionalAction
        group.add_argument(option.flag, dest=dest, action=action, default=None, help=text)
        return
    if kind is bool:
        name = option.flag if default is False else "--no-" + option.flag[2:]
        action = "store_true" if default is False else "store_false"
        text = text if default is False else "do not " + text
        group.add_argument(name, dest=dest, action=action, help=text)
        return
    text = _with_default(text, default)
    group.add_argument(
        option.flag,
        dest=dest,
        type=(parse or _converter(option)) if option.choices is None else str,
        choices=option.choices,
        default=default,
        metavar=option.metavar or (None if option.choices else option.name.upper()),
        help=text,
    )


def add_job_flags(
    parser: argparse.ArgumentParser,
    defaults: dict[str, Any],
    notes: dict[str, str] | None = None,
) -> None:
    """Add ``train.py``'s flags of the :class:`TrainConfig` fields named in ``defaults`` to an
    experiment's ``parser``, each with its declared type, check and help (one place for each
    flag) and the experiment's default; ``notes`` appends what a flag means in that
    experiment to its help."""
    declared = {option.name: option for option, _ in job_options()}
    for name, default in defaults.items():
        option = declared[name]
        if notes and name in notes:
            option = replace(option, help=f"{option.help}; {notes[name]}")
        _add(parser, option, default, name)


def _with_default(text: str, default: Any) -> str:
    """A flag's help with its default, as ``--help`` writes it (``0.5,0.5`` for a tuple), unless
    the help already names its default or there is none."""
    if default is None or "default" in text:
        return text
    shown = ",".join(f"{v:g}" for v in default) if isinstance(default, tuple) else str(default)
    return f"{text} (default: {shown})"


def _merged(kind: str, name: str, owners: list[tuple[str, Option]]) -> Option:
    """The one flag of the option ``name`` that the tasks or learners ``owners`` declare: each
    one's help (with its constructor's default) after its name, the same help once."""
    texts: dict[str, list[str]] = {}
    for owner, option in owners:
        text = _with_default(option.help, constructor_default(OWNERS[kind][owner], name))
        texts.setdefault(text, []).append(owner)
    metavars = dict.fromkeys(o.metavar for _, o in owners if o.metavar is not None)
    choices = [c for _, o in owners for c in o.choices or ()]
    first = owners[0][1]
    return Option(
        name,
        first.type,
        "; ".join(f"{', '.join(who)}: {text}" for text, who in texts.items()),
        choices=tuple(dict.fromkeys(choices)) or None,
        metavar="|".join(metavars) or None,
    )


def parser(
    tasks: Iterable[str] | None = None,
    learners: Iterable[str] | None = None,
    add_help: bool = True,
) -> argparse.ArgumentParser:
    """The ``train.py`` parser: one flag per :class:`TrainConfig` field, then one per option
    that the tasks ``tasks`` and learners ``learners`` declare (default: all of them), grouped
    in ``--help`` by the classes that declare it. A flag of a task option sets
    ``task_options.NAME`` (``learner_options.NAME`` for a learner's)."""
    p = Parser(
        prog="train.py",
        add_help=add_help,
        description="Learn DMP shape parameters with PI² and the comparison learners of "
        "Theodorou, Buchli & Schaal (JMLR 2010).",
    )
    p.add_argument(
        "--list-robots",
        action=ListRobots,
        help="list the URDFs shipped with torchpi2 (names for --urdf) and exit",
    )
    for option, default in job_options():
        _add(p, option, default, option.name)
    groups: dict[str, Any] = {}
    for kind, names in (("task", tasks), ("learner", learners)):
        for name, owners in declarations(kind, names).items():
            who = ", ".join(owner for owner, _ in owners)
            title = f"options of {kind}{'s' * (len(owners) > 1)} {who}"
            group = groups.get(title) or groups.setdefault(title, p.add_argument_group(title))
            parse = _any_of([_converter(option) for _, option in owners])
            _add(group, _merged(kind, name, owners), None, f"{kind}_options.{name}", parse)
    return p


def chosen_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser of the command line ``argv``: the job's flags and the options of the task and
    learner it chooses, or of all of them for ``--help`` and ``--resume``."""
    first = parser(tasks=(), learners=(), add_help=False)
    first.add_argument("-h", "--help", action="store_true", dest="asks_help")
    chosen, _ = first.parse_known_args(argv)
    if chosen.asks_help or chosen.resume is not None:
        return parser()
    return parser([chosen.task], [chosen.learner])


def _arguments(argv: list[str] | None, defaults: bool = True) -> dict[str, Any]:
    """Destination → value of the flags of ``argv`` (only those given unless ``defaults``);
    a flag that the chosen task or learner does not declare exits 2 naming those that do."""
    p = chosen_parser(argv)
    if not defaults:
        for action in p._actions:
            action.default = argparse.SUPPRESS
    args, extra = p.parse_known_args(argv)
    for token in extra:
        name = token.split("=")[0][2:].replace("-", "_")
        for kind in OWNERS:
            if token.startswith("--") and name in declarations(kind):
                owner = getattr(args, kind, getattr(TrainConfig, kind))
                p.error(no_such_option(kind, owner, name))
    if extra:
        p.error(f"unrecognized arguments: {' '.join(extra)}")
    return vars(args)


class ListRobots(argparse.Action):
    """``--list-robots``: print the shipped URDFs (:func:`robot_lines`) and exit."""

    def __init__(self, option_strings: list[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *args: Any) -> NoReturn:
        print("\n".join(robot_lines()))
        parser.exit()


def robot_lines() -> list[str]:
    """One line per shipped URDF: its name for ``--urdf``, movable joints and end-effector links
    (with the DOFs from the root to each)."""
    from torchpi2.robots.urdf import load_urdf, shipped_urdfs, urdf_file
    from torchpi2.tasks.arm_urdf import _serial_links, leaf_links

    lines = []
    for name in shipped_urdfs():
        model = load_urdf(urdf_file(name))
        movable = sum(j.type != "fixed" for j in model.robot.joints)
        tips = ", ".join(f"{t} ({len(_serial_links(model, t)[1])})" for t in leaf_links(model))
        lines.append(f"{name}: {movable} movable joints; end-effector links (DOFs): {tips}")
    return lines


def config_from_args(argv: list[str] | None = None) -> TrainConfig:
    """The :class:`TrainConfig` of command-line arguments (exits 2 on a bad flag)."""
    values: dict[str, Any] = {"task_options": {}, "learner_options": {}}
    for dest, value in _arguments(argv).items():
        where, _, name = dest.rpartition(".")
        if not where:
            values[dest] = value
        elif value is not None:
            values[where][name] = value
    return TrainConfig(**values)


def given_flags(argv: list[str] | None = None) -> set[str]:
    """The :class:`TrainConfig` fields and task or learner options the command line sets,
    whatever their value (so that ``--resume`` can tell ``--seed 0`` given from the default):
    the arguments parsed again with every default suppressed."""
    return {dest.rpartition(".")[2] for dest in _arguments(argv, defaults=False)}


class Terminated(KeyboardInterrupt):
    """SIGTERM (``kill``, ``docker stop``, Slurm, Ray): handled like Ctrl-C, exit status 143."""


class Signals(Callback):
    """SIGINT (Ctrl-C) and SIGTERM stop the run at the end of the update in progress.

    The first signal is only remembered, so it can neither be swallowed by a third-party
    ``except BaseException`` (some imports have one) nor cut an update in half; :meth:`check`,
    called after the job is built and before every update, raises it as ``KeyboardInterrupt``
    (:class:`Terminated` for SIGTERM), and the run writes its checkpoint and summary. A second
    signal interrupts at once. ``received`` carries the signals remembered before (by
    ``train.py`` while torch imported), so none is lost between two handlers.
    """

    def __init__(self, received: list[int] | None = None) -> None:
        self.received: list[int] = [] if received is None else received

    def __enter__(self) -> Signals:
        self.previous = {s: signal.signal(s, self.handle) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def __exit__(self, *exc: object) -> None:
        for number, handler in self.previous.items():
            signal.signal(number, handler)

    def handle(self, number: int, frame: object) -> None:
        self.received.append(number)
        if len(self.received) > 1:
            self.check()

    def check(self) -> None:
        """Raise the interrupt of the last signal received, if any."""
        if self.received:
            raise Terminated if self.received[-1] == signal.SIGTERM else KeyboardInterrupt

    def before_update(self, learner: Learner) -> None:
        self.check()


def main(argv: list[str] | None = None, received: list[int] | None = None) -> int:
    """Run ``train.py``; returns the exit status (0, 1 on an error, 2 on a bad flag, 130 on
    Ctrl-C, 143 on SIGTERM). ``received``: signals already remembered (see :class:`Signals`)."""
    with Signals(received) as signals:
        try:
            config = config_from_args(argv)
            from torchpi2.training import train

            signals.check()
            result = train(config, callbacks=[signals], given=given_flags(argv))
            if signals.received:  # a signal during the last update: the run is saved, say so
                save = result["config"]["save"]
                print(
                    "interrupted" + (f"; checkpoint written to {save}" * bool(save)),
                    file=sys.stderr,
                )
                return 143 if signals.received[-1] == signal.SIGTERM else 130
        except TrainingError as err:
            print(f"error: {err}", file=sys.stderr)
            return 1
        except KeyboardInterrupt as err:
            saved_to = getattr(err, "saved_to", None)
            saved = f"; checkpoint written to {saved_to}" if saved_to else ""
            failed = getattr(err, "write_error", None)
            print(f"interrupted{saved}" + (f"; {failed}" if failed else ""), file=sys.stderr)
            return 143 if isinstance(err, Terminated) else 130
    try:
        report(result)
        sys.stdout.flush()
    except OSError as err:  # a closed pipe, a full device
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # nothing more to flush
        print(f"error: cannot write to stdout: {err.strerror or err}", file=sys.stderr)
        return 1
    return 0


def report(result: dict[str, Any]) -> None:
    """Print the run's two-line report (costs, where the logs are) on stdout."""
    runs = len(result["costs_per_run"])
    spread = f" ± {result['final_cost_std']:.4g} over {runs} runs" if runs > 1 else ""
    print(
        f"{result['learner']} on {result['task']}: cost {result['initial_cost']:.4g} → "
        f"{result['final_cost']:.4g}{spread} after {result['updates']} updates "
        f"({result['total_rollouts'][-1]} roll-outs per run, {result['wall_time_s']:.1f} s)"
    )
    run_dir = Path(result["run_dir"])
    print(f"logs: {run_dir}  (tensorboard --logdir {run_dir.parent})")
