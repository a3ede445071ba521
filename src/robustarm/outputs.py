"""Results files: provenance, JSON and CSV, written atomically."""

from __future__ import annotations

import contextlib
import csv
import datetime
import io
import json
import os
import platform
import shutil
import sys
import tempfile
from collections.abc import Iterator, Sequence
from importlib import metadata
from pathlib import Path

import numpy as np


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


class OutputDir:
    """Files staged in a hidden folder inside ``root``, moved in place on success.

    Nothing is moved if the block raises, so a failed run never leaves a file
    that looks complete; each file appears by an atomic ``os.replace``.
    """

    def __init__(self, root: Path, staging: Path):
        self.root, self.staging = root, staging
        self.names: list[str] = []

    def path(self, name: str) -> Path:
        self.names.append(name)
        return self.staging / name

    def write_text(self, name: str, text: str) -> Path:
        target = self.path(name)
        target.write_text(text, encoding="utf-8")
        return target


@contextlib.contextmanager
def atomic_output(root: str | Path) -> Iterator[OutputDir]:
    root = Path(root)
    created = not root.exists()
    root.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".robustarm-", dir=root))
    try:
        out = OutputDir(root, staging)
        yield out
        for name in out.names:
            os.replace(staging / name, root / name)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        if created:
            with contextlib.suppress(OSError):
                root.rmdir()
        raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
