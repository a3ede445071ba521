"""Results files: provenance, JSON and CSV; output directories checked first and written as a whole."""

from __future__ import annotations

import contextlib
import csv
import ctypes
import datetime
import errno
import io
import json
import os
import platform
import secrets
import shutil
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from importlib import metadata
from pathlib import Path

import numpy as np

from .errors import InputError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None


def provenance(settings: dict | None = None) -> dict:
    """Versions, machine and settings, recorded in every results file."""
    versions = {"python": platform.python_version()}
    for package in ("robustarm", "numpy", "scipy", "control", "matplotlib", "numba", "cvxpy", "pin",
                    "example-robot-data"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return {
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "versions": versions,
        "platform": platform.platform(),
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "settings": settings or {},
    }


def to_jsonable(value):
    """NumPy arrays and scalars to lists and floats; complex to [re, im]; NaN to None."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (complex, np.complexfloating)):
        return [to_jsonable(value.real), to_jsonable(value.imag)]
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def dumps(value) -> str:
    return json.dumps(to_jsonable(value), indent=2, allow_nan=False) + "\n"


def csv_text(header: Sequence[str], columns: Sequence[np.ndarray]) -> str:
    """CSV with full float precision (repr), one row per sample."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in np.column_stack(columns):
        writer.writerow([repr(float(v)) for v in row])
    return buffer.getvalue()


MARKER = ".robustarm.json"
"""Written last into every output directory: the command that wrote it and its file names."""
_STAGING = ".robustarm-"
"""``.{name}{_STAGING}XXXX`` next to ``{name}``: a directory being written (or left by a killed run)."""


def _out_error(flag: str, root, text: str) -> InputError:
    return InputError(f"{flag} {os.fspath(root)!s}: {text}")


def check_output_dir(root: str | os.PathLike, command: str, *, flag: str = "--out", replace: bool = True) -> Path:
    """Check, before anything is computed, that ``command`` can write its output directory ``root``.

    Parameters
    ----------
    root : path
        The output directory; need not exist.
    command : str
        The command writing it (``simulate``, ``verify``, ...), recorded in
        :data:`MARKER`: a directory is replaced only by the command that wrote it.
    flag : str
        The option named in the messages.
    replace : bool
        Check the contents too: ``root`` must be absent, empty, or an earlier
        output of ``command`` holding only the files it wrote (it is then
        replaced whole). ``False`` leaves the contents to the caller (a
        campaign's resume).

    Returns
    -------
    Path
        ``root`` made absolute, symbolic links resolved.

    Raises
    ------
    InputError
        Naming ``flag``: an empty path, a filesystem root, a mount point, the
        current directory or one containing it, an existing file (never
        touched), a path under a file, a place where no directory can be
        created (read-only, no permission), or contents ``command`` did not write.
    """
    text = os.fspath(root)
    if not str(text).strip():
        raise InputError(f"{flag}: expected a directory path, got {str(text)!r}")
    try:
        return _check_location(Path(text), text, command, flag, replace)
    except OSError as exc:  # a folder on the way that cannot be read or searched
        raise _out_error(flag, text, f"cannot be inspected: {exc.strerror}: {exc.filename}") from None


def _check_location(path: Path, text, command: str, flag: str, replace: bool) -> Path:
    path = path.resolve()
    if path.parent == path or os.path.ismount(path):
        raise _out_error(flag, text, "a filesystem root or mount point is not replaced; name a directory inside it")
    cwd = Path.cwd().resolve()
    if path == cwd or path in cwd.parents:
        raise _out_error(flag, text, "is the current directory or contains it; name a new directory")
    if path.exists() and not path.is_dir():
        raise _out_error(flag, text, "exists and is not a directory (an existing file is never replaced)")
    ancestor = path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise _out_error(flag, text, f"{ancestor} is a file, so no directory can be made under it")
    try:  # the one reliable test (permissions, read-only filesystems, root): make a directory there
        os.rmdir(tempfile.mkdtemp(prefix=f".{path.name}.robustarm~probe-", dir=ancestor))
    except OSError as exc:
        raise _out_error(flag, text, f"cannot create a directory in {ancestor}: {exc.strerror}") from None
    if replace and path.is_dir():
        _check_replaceable(path, command, flag, text)
    return path


def _check_replaceable(path: Path, command: str, flag: str, text) -> None:
    names = set(os.listdir(path))
    if not names:
        return
    try:
        marker = json.loads((path / MARKER).read_text(encoding="utf-8"))
        wrote, files = marker["command"], set(marker["files"])
    except (OSError, ValueError, TypeError, KeyError):
        raise _out_error(flag, text, f"directory is not empty and is not an earlier 'robustarm {command}' output; "
                                     "choose another DIR or empty it") from None
    if wrote != command:
        raise _out_error(flag, text, f"holds the output of 'robustarm {wrote}', not of 'robustarm {command}'; "
                                     "choose another DIR")
    foreign = sorted(names - files - {MARKER})
    if foreign:
        raise _out_error(flag, text, f"holds files robustarm did not write ({', '.join(foreign[:5])}"
                                     f"{', ...' if len(foreign) > 5 else ''}); choose another DIR or remove them")


class OutputDir:
    """Files staged in a hidden sibling of ``root``; the whole folder replaces ``root`` on success."""

    def __init__(self, root: Path, staging: Path):
        self.root, self.staging = root, staging
        self.names: list[str] = []
        self.failed: list[str] = []
        """One line per figure that could not be drawn (:meth:`figure`): the rest of the folder is written."""

    def figure(self, name: str, render: Callable[[], bytes | None]) -> None:
        """Write ``render()``'s bytes as ``name`` (None: ``render`` wrote its own files); if drawing fails, say so
        in :attr:`failed` and go on: a figure that cannot be drawn never discards the computed results."""
        try:
            data = render()
            if data is not None:
                self.path(name).write_bytes(data)
        except Exception as exc:  # whatever the plotting library raises: the data files are what counts
            text = " ".join(str(exc).split())
            self.failed.append(f"{name}: {type(exc).__name__}: {text[:200]}")

    def figure_failures(self) -> str:
        """"" when every figure was drawn, else one line naming the figures not drawn and why."""
        if not self.failed:
            return ""
        return (f"{len(self.failed)} figure(s) not drawn (the data files are written): " + "; ".join(self.failed))

    def path(self, name: str) -> Path:
        self.names.append(name)
        return self.staging / name

    def write_text(self, name: str, text: str) -> Path:
        target = self.path(name)
        target.write_text(text, encoding="utf-8")
        return target


@contextlib.contextmanager
def locked(directory: Path, what: str) -> Iterator[None]:
    """Hold an exclusive lock on ``directory`` (``flock`` on its descriptor, released when the process dies).

    Raises :class:`~robustarm.errors.InputError` naming ``what`` when another
    process holds it. Without ``fcntl`` (Windows) nothing is locked.
    """
    fd = os.open(directory, os.O_RDONLY)
    try:
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise InputError(f"{what}: another robustarm run is writing there now; wait for it or choose "
                                 "another DIR") from None
        yield
    finally:
        os.close(fd)


def _stale(path: Path) -> bool:
    """A staging directory no live process holds (its writer was killed), so safe to delete."""
    try:
        with locked(path, str(path)):
            return True
    except (InputError, OSError):
        return False


def clean_stale_staging(root: Path) -> None:
    """Delete the staging directories earlier runs into ``root`` left behind (killed before they finished)."""
    with contextlib.suppress(OSError):
        for entry in root.parent.iterdir():
            if entry.name.startswith(f".{root.name}{_STAGING}") and entry.is_dir() and not entry.is_symlink() \
                    and _stale(entry):
                shutil.rmtree(entry, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two directories in one step (Linux ``renameat2(RENAME_EXCHANGE)``); ``False`` where unsupported."""
    rename = getattr(_libc(), "renameat2", None)
    if rename is None:
        return False
    at_fdcwd, rename_exchange = -100, 2
    if rename(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.EPERM):
        return False
    raise OSError(code, os.strerror(code), str(b))


def _libc():
    try:
        return ctypes.CDLL(None, use_errno=True)
    except OSError:
        return None


def _swap_in(staging: Path, root: Path) -> None:
    """``staging`` becomes ``root``: one rename (onto nothing or an empty folder) or one exchange."""
    try:
        os.rename(staging, root)
        return
    except OSError as exc:
        if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
            raise
    if _exchange(staging, root):  # staging now holds the old output
        shutil.rmtree(staging, ignore_errors=True)
        return
    # no atomic exchange: two renames; a crash between them leaves root absent, never mixed
    old = Path(tempfile.mkdtemp(prefix=f".{root.name}{_STAGING}old-", dir=root.parent))
    os.rename(root, old / "old")
    os.rename(staging, root)
    shutil.rmtree(old, ignore_errors=True)


def _carry(root: Path, staging: Path, keep: Sequence[str]) -> None:
    """The kept entries of ``root`` into ``staging``, files hard-linked (copied where links fail)."""
    def link(src, dst):
        try:
            os.link(src, dst)
        except OSError:
            shutil.copy2(src, dst)

    for name in keep:
        src = root / name
        if src.is_dir():
            shutil.copytree(src, staging / name, copy_function=link,
                            ignore=lambda _, names: [n for n in names if n.startswith(".")])
        elif src.exists():
            link(src, staging / name)


def _new_staging(root: Path) -> Path:
    """A new hidden sibling of ``root``, with the mode ``root`` has (or the umask's default, not mkdtemp's 0700)."""
    while True:
        staging = root.parent / f".{root.name}{_STAGING}{secrets.token_hex(4)}"
        try:
            staging.mkdir()
        except FileExistsError:
            continue
        if root.is_dir():
            os.chmod(staging, stat.S_IMODE(root.stat().st_mode))
        return staging


@contextlib.contextmanager
def atomic_output(root: str | os.PathLike, command: str, *, keep: Sequence[str] = (),
                  flag: str = "--out") -> Iterator[OutputDir]:
    """Write the output directory ``root`` as a whole.

    Files go into a hidden sibling ``.NAME.robustarm-XXXX`` (locked while it
    is written); when the block succeeds, :data:`MARKER` is written last and
    the folder replaces ``root`` in one rename, so ``root`` is either the old
    output or the new one, never a mix, and names the new run does not write
    do not survive. If the block raises, nothing changes. Staging left by a
    killed run is deleted by the next run into ``root``.

    Parameters
    ----------
    root : path
        Checked by :func:`check_output_dir` on entry and again before the swap.
    command : str
        Recorded in the marker.
    keep : sequence of str
        Entries of the existing ``root`` carried into the new folder (a
        campaign's manifest and chunks); its contents are then the caller's to check.
    flag : str
        The option named in the messages.
    """
    path = check_output_dir(root, command, flag=flag, replace=not keep)
    missing = [p for p in (path.parent, *path.parent.parents) if not p.exists()]
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_stale_staging(path)
    staging = _new_staging(path)
    try:
        with locked(staging, str(staging)):
            out = OutputDir(path, staging)
            yield out
            if keep and path.is_dir():
                _carry(path, staging, keep)
            check_output_dir(root, command, flag=flag, replace=not keep)
            names = sorted(n for n in os.listdir(staging))
            (staging / MARKER).write_text(json.dumps({"command": command, "files": names}, indent=2) + "\n",
                                          encoding="utf-8")
            _swap_in(staging, path)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        for parent in missing:  # the folders made for it, innermost first, if still empty
            with contextlib.suppress(OSError):
                parent.rmdir()
        raise
