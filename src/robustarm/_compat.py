"""Old module paths, kept importable for one release with a ``DeprecationWarning``.

The package was laid out anew as the data flows (see ARCHITECTURE.md). An
import of an old path, e.g. ``robustarm.jobs``, gives a module that forwards
every attribute to the new one and warns once; nothing else may use them.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

MOVED = {
    "robustarm.trajectories": "robustarm.references.joint",
    "robustarm.task_space_paths": "robustarm.references.paths",
    "robustarm.task_space": "robustarm.references.task_space",
    "robustarm.analysis.hinf": "robustarm.lti.hinf",
    "robustarm.jobs": "robustarm.pipeline.arm",
    "robustarm.joint_jobs": "robustarm.pipeline.joint",
    "robustarm.design.pid_adjust": "robustarm.pipeline.pid_adjust",
    "robustarm.campaign": "robustarm.studies.campaign",
    "robustarm.controller_comparison": "robustarm.studies.compare",
    "robustarm.strip_optimization": "robustarm.studies.strip",
    "robustarm.lmi_optimization": "robustarm.studies.lmi",
    "robustarm.simulate.batched": "robustarm.simulate.compiled",
}
"""Old module path -> new module path."""


class _Forward(types.ModuleType):
    """A module whose attributes are the new module's (PEP 562 would do for reads; this also lists them)."""

    def __getattr__(self, name):
        return getattr(importlib.import_module(self.__dict__["_target"]), name)

    def __dir__(self):
        return dir(importlib.import_module(self.__dict__["_target"]))


class _Finder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, fullname, path=None, target=None):
        return importlib.util.spec_from_loader(fullname, self) if fullname in MOVED else None

    def create_module(self, spec):
        module = _Forward(spec.name, f"Deprecated alias of {MOVED[spec.name]}.")
        module.__dict__["_target"] = MOVED[spec.name]
        return module

    def exec_module(self, module):
        warnings.warn(f"{module.__name__} is deprecated and goes in the next release; import "
                      f"{module.__dict__['_target']} instead", DeprecationWarning, stacklevel=2)


def install() -> None:
    """Put the finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(finder, _Finder) for finder in sys.meta_path):
        sys.meta_path.insert(0, _Finder())
