"""Files of a run: checked paths, atomic writes, a lock, and checkpoints that never run code.

A checkpoint holds only tensors, numbers, strings, lists and dicts, and is read with
``torch.load(..., weights_only=True)``: a file that holds anything else (e.g. a pickle that would
call ``os.system``) is refused without running it, and so is a tensor that claims more elements
than its storage holds (an expanded view that would cost gigabytes once copied). Every file is
written to a temporary file in the same folder and then moved over the old one (``os.replace``),
so a run killed while writing, or a full disk, leaves the previous complete file. Only regular
files and new paths are written: never through a symbolic link, onto a device, FIFO or socket.
"""

from __future__ import annotations

import errno
import io
import json
import os
import pickle
import stat
import tempfile
import warnings
from pathlib import Path
from typing import Any

import torch

SCHEMA = 3
"""The checkpoint format this torchpi2 writes and reads (1: before the format had a number; it
also held the run directory; 2: the task's and learner's options were settings of the config
of their own, ``dof``, ``urdf``, ``fisher``, …, instead of its ``task_options`` and
``learner_options``)."""
KEYS = ("version", "config", "learner", "generator", "history")
"""What a torchpi2 checkpoint holds: the learning state only, no path that decides where files
are written."""
NAME_MARGIN = len(".") + len(".12345678.tmp")
"""Characters a temporary file's name adds to the name of the file it replaces."""


class PathError(ValueError):
    """A path that cannot be used; the message names it and says why."""


def _first_existing(path: Path) -> Path:
    """``path`` or its nearest existing ancestor."""
    for candidate in (path, *path.parents):
        try:
            if candidate.exists():
                return candidate
        except OSError:  # e.g. a name too long to look up
            continue
    return Path(".")


def _check_names(path: Path, what: str, margin: int = 0) -> None:
    """Every part of ``path`` short enough for its file system (``margin`` more characters for
    the last one, e.g. for a temporary file's name)."""
    existing = _first_existing(path.parent)
    try:
        limit = os.pathconf(existing, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    parts = path.parts
    for i, part in enumerate(parts):
        extra = margin if i == len(parts) - 1 else 0
        if len(os.fsencode(part)) + extra > limit:
            raise PathError(
                f"{what} {_short(path)!r}: the name {_short(Path(part))!r} has "
                f"{len(os.fsencode(part))} characters, more than the {limit - extra} allowed here"
            )


def _short(path: Path) -> str:
    """``path`` as text, cut to 60 characters for messages."""
    text = str(path)
    return text if len(text) <= 60 else text[:40] + "…" + text[-19:]


def _probe(directory: Path, what: str) -> None:
    """Check that ``directory`` is, or can be made, a writable folder (by writing a temporary
    file into its nearest existing ancestor, which also catches read-only file systems); creates
    nothing. Raises :class:`PathError`."""
    existing = _first_existing(directory)
    if not existing.is_dir():
        raise PathError(
            f"{what} {_short(directory)!r}: {_short(existing)!r} is a file, not a folder"
        )
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as err:
        raise PathError(f"{what} {_short(directory)!r} is not writable: {err.strerror}") from None


def _kind(mode: int) -> str | None:
    """What a non-regular file is, e.g. ``"a device"`` (``None`` for a regular file)."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def refuse_non_regular(path: Path, what: str) -> None:
    """Raise :class:`PathError` if ``path`` is a symbolic link or exists as anything but a regular
    file (a folder, device, FIFO or socket)."""
    try:
        mode = os.lstat(path).st_mode
    except OSError:  # a new path (or under a file, which the folder's check names)
        return
    if stat.S_ISLNK(mode):
        raise PathError(
            f"{what} {_short(path)!r} is a symbolic link; torchpi2 writes only regular files "
            "and new paths (give the link's target)"
        )
    kind = _kind(mode)
    if kind is not None:
        raise PathError(f"{what} {_short(path)!r} is {kind}, not a file")


def check_output_file(
    path: str | os.PathLike[str], what: str, inputs: dict[str, str] | None = None
) -> Path:
    """A file the run will write (e.g. ``--save``): a new path or a regular file (not a link,
    folder, device, FIFO or socket), none of the run's ``inputs`` (``{flag: path}``), with a
    name its file system takes, in a folder that exists or can be made, writable."""
    p = Path(path)
    _check_names(p, what, NAME_MARGIN)
    refuse_non_regular(p, what)
    for flag, other in (inputs or {}).items():
        try:
            same = p.exists() and os.path.samefile(p, other)
        except OSError:
            same = False
        if same:
            raise PathError(f"{what} {_short(p)!r} is the run's input {flag} {other!r}")
    _probe(p.parent, f"{what}: the folder of")
    return p


def check_output_dir(path: str | os.PathLike[str], what: str) -> Path:
    """A folder the run will write into (e.g. ``--logdir``): not a file, writable."""
    p = Path(path)
    _check_names(p / "x", what)
    if p.exists() and not p.is_dir():
        raise PathError(f"{what} {_short(p)!r} is a file, not a folder")
    _probe(p, what)
    return p


def write_atomic(path: str | os.PathLike[str], write: Any) -> None:
    """Write ``path`` through ``write(file)`` on a temporary file, then replace ``path``.

    Missing parent folders are made. ``path`` must be a new path or a regular file
    (:class:`PathError` otherwise). On any error (e.g. ``OSError`` of a full disk) the
    temporary file is removed and ``path`` keeps its previous content.
    The file gets the permissions of any file the process creates (0644 under the usual umask
    022, as TensorBoard's event files), not ``mkstemp``'s private 0600: results folders are shared.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        refuse_non_regular(p, "the file")  # made a link or device since the run started
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    """The process's umask (reading it means setting it: set back at once)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def save_checkpoint(path: str | os.PathLike[str], state: dict[str, Any]) -> None:
    """Write a checkpoint atomically (the previous one stays until the new one is complete);
    ``state`` gets the format number :data:`SCHEMA` as ``"version"``. It is serialised in memory
    first, so that a failing disk raises its ``OSError`` (torch's zip writer would turn it into
    a ``RuntimeError`` of its own)."""
    buffer = io.BytesIO()
    torch.save({"version": SCHEMA, **state}, buffer)
    write_atomic(path, lambda f: f.write(buffer.getbuffer()))


def save_json(path: str | os.PathLike[str], data: dict[str, Any]) -> None:
    """Write ``data`` as indented JSON, atomically."""
    write_atomic(path, lambda f: f.write(json.dumps(data, indent=1).encode()))


def _oversized(state: Any) -> str | None:
    """Where in ``state`` a tensor claims more elements than its storage holds, else ``None``."""
    stack: list[tuple[str, Any]] = [("", state)]
    while stack:
        where, value = stack.pop()
        if isinstance(value, torch.Tensor):
            held = value.untyped_storage().nbytes()
            if value.numel() * value.element_size() > held:
                return (
                    f"{where.lstrip('.') or 'a tensor'} {list(value.shape)} ({held} bytes stored)"
                )
        elif isinstance(value, dict):
            stack.extend((f"{where}.{key}", item) for key, item in value.items())
        elif isinstance(value, list | tuple):
            stack.extend((f"{where}[{i}]", item) for i, item in enumerate(value))
    return None


def load_checkpoint(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a checkpoint without running any code from it.

    Raises:
        PathError: the file is missing, a folder, empty, unreadable, not a checkpoint, of
            another format, holds objects other than tensors, numbers, strings, lists and dicts
            (refused unread), or a tensor larger than its stored data (an expanded view).
    """
    p = Path(path)
    name = _short(p)
    if not p.exists():
        raise PathError(f"checkpoint {name!r} not found")
    if not p.is_file():
        raise PathError(f"checkpoint {name!r} is not a file")
    if p.stat().st_size == 0:
        raise PathError(f"checkpoint {name!r} is empty (0 bytes)")
    try:
        with warnings.catch_warnings():  # e.g. torch's note on a foreign pickle protocol
            warnings.simplefilter("ignore")
            state = torch.load(p, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        detail = " ".join(str(err).split())
        if "GLOBAL" in detail or "Unsupported global" in detail:  # a class or function in it
            raise PathError(
                f"checkpoint {name!r} refused: it holds objects other than tensors, numbers, "
                "strings, lists and dicts, and loading it could run code"
            ) from None
        reason = detail.split("WeightsUnpickler error:")[-1].split("Check the documentation")[0]
        raise PathError(
            f"checkpoint {name!r} is not a torchpi2 checkpoint (not a file of torch.save: "
            f"{reason.strip()[:120] or 'unreadable'})"
        ) from None
    except OSError as err:
        raise PathError(f"checkpoint {name!r} is not readable: {err.strerror}") from None
    except Exception as err:  # torch raises many types for truncated or foreign files
        detail = " ".join(str(err).split())[:200] or type(err).__name__
        raise PathError(f"checkpoint {name!r} is not readable: {detail}") from None
    if not isinstance(state, dict) or not set(KEYS) - {"version"} <= state.keys():
        raise PathError(f"checkpoint {name!r} is not a torchpi2 checkpoint")
    version = state.get("version", 1)
    if version != SCHEMA:
        raise PathError(
            f"checkpoint {name!r} has format {version!r}; this torchpi2 reads format {SCHEMA} "
            "only (run the job again to make one)"
        )
    oversized = _oversized(state)
    if oversized is not None:
        raise PathError(f"checkpoint {name!r} refused: {oversized} is larger than its data")
    return state


class RunLock:
    """``{path}.lock``, holding this process's PID while a run writes ``path``.

    A second run that would write the same file stops with the first one's PID; a lock whose
    process no longer exists (a run killed with SIGKILL) is taken over. A small file of our own
    instead of ``fcntl``/``filelock`` locks: those vanish with the process and so cannot say
    which run holds the file, and are unreliable on network file systems.
    """

    def __init__(self, path: str | os.PathLike[str], what: str) -> None:
        self.path = Path(f"{os.fspath(path)}.lock")
        self.what, self.target = what, Path(path)
        self.held = False

    def acquire(self) -> None:
        """Take the lock; :class:`PathError` if a live process holds it."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                owner = self._owner()
                if owner is not None and _alive(owner):
                    raise PathError(
                        f"{self.what} {_short(self.target)!r} is being written by another run "
                        f"(PID {owner}, lock {_short(self.path)!r}); wait for it, or delete the "
                        "lock if no such run exists"
                    ) from None
                self.path.unlink(missing_ok=True)  # a stale lock: its run is gone
                continue
            with os.fdopen(fd, "w") as f:
                f.write(f"{os.getpid()}\n")
            self.held = True
            return
        raise PathError(f"{self.what}: could not take the lock {_short(self.path)!r}")

    def _owner(self) -> int | None:
        try:
            return int(self.path.read_text().split()[0])
        except (OSError, ValueError, IndexError):
            return None

    def release(self) -> None:
        """Remove the lock if this process holds it."""
        if self.held and self._owner() == os.getpid():
            self.path.unlink(missing_ok=True)
        self.held = False


def _alive(pid: int) -> bool:
    """Whether a process ``pid`` exists."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError as err:
        return err.errno != errno.ESRCH
    return True
