"""Reading TOML tables: every error names the file, the table and the key."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np


from .._validate import shown
from ..errors import InputError, ScenarioError  # noqa: F401 (ScenarioError re-exported)


class Table:
    """A TOML table being read: tracks the keys used, names them in errors."""

    def __init__(self, source: str, name: str, data: object, *, required: bool = True):
        self.source, self.name = source, name
        if data is None and not required:
            data = {}
        if not isinstance(data, Mapping):
            raise self.error(f"expected a table [{name}], got {type(data).__name__ if data is not None else 'nothing'}")
        self.data = dict(data)
        self.used: set[str] = set()

    def error(self, text: str, key: str | None = None) -> ScenarioError:
        where = f"[{self.name}]" + (f" {key}" if key else "")
        return ScenarioError(f"{self.source}: {where}: {text}")

    def get(self, key: str, default: Any = ..., *, kind: type | tuple[type, ...] | None = None) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is ...:
                raise self.error("missing required key", key)
            return default
        value = self.data[key]
        if kind is not None and (not isinstance(value, kind) or isinstance(value, bool) and bool not in _as_tuple(kind)):
            names = " or ".join(k.__name__ for k in _as_tuple(kind))
            raise self.error(f"expected {names}, got {shown(value)}", key)
        return value

    def build(self, factory: Callable[..., Any], *, rename: Mapping[str, str] | None = None, **kwargs: Any) -> Any:
        """Call a library constructor; its ValueError/TypeError names the key.

        ``rename`` maps the library's argument names to the file's keys, so the
        message names what the user wrote (``mass``, not ``mass_error``).
        """
        try:
            return factory(**kwargs)
        except InputError as exc:  # bad values only: an internal error stays one
            text = str(exc)
            for argument, key in (rename or {}).items():
                if text.startswith(argument):
                    text = key + text[len(argument):]
            raise ScenarioError(f"{self.source}: [{self.name}] {text}") from None

    def finish(self, allowed_tables: tuple[str, ...] = ()) -> None:
        unknown = sorted(set(self.data) - self.used - set(allowed_tables))
        if unknown:
            raise self.error(f"unknown key {shown(unknown[0])}; expected one of {sorted(self.used)}")


def _as_tuple(kind):
    return kind if isinstance(kind, tuple) else (kind,)


NUMBER = (int, float)


def vector(table: "Table", key: str, n: int | None, default: np.ndarray | None = None, *,
           per: str = " (one per joint)") -> np.ndarray:
    """A list of finite numbers under ``key``, ``n`` of them if given (``default`` when absent)."""
    value = table.get(key, ... if default is None else None, kind=list)
    if value is None:
        return default
    if n is not None and len(value) != n:
        raise table.error(f"expected {n} entries{per}, got {len(value)}", key)
    if not value:
        raise table.error("expected at least one entry, got an empty list", key)
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, NUMBER) or not np.isfinite(v):
            raise table.error(f"expected a finite number, got {shown(v)}", f"{key}[{i}]")
        out.append(float(v))
    return np.asarray(out)
