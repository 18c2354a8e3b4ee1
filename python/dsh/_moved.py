"""Old import paths that keep working for a while, each with a DeprecationWarning that names
the new place: the modules that moved when the package took its layers (issue 27) are served
from ``MODULES`` by an import hook, so no stub file clutters the layers they left; a name
that moved inside a module uses ``warn`` from its module's ``__getattr__`` (PEP 562)."""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import types
import warnings
from collections.abc import Callable, Sequence

#: Old module -> the module it moved to; every name of the new one works from the old one.
MODULES = {
    "dsh.robots": "dsh.robot",
    "dsh.robots.sim": "dsh.robot.sim",
    "dsh.robots.network": "dsh.robot.network",
    "dsh.robots.ros2": "dsh.robot.ros2",
    "dsh.viewer.snapshot": "dsh.snapshot",
    "dsh.sweep": "dsh.experiments.sweep",
    "dsh.study": "dsh.experiments.study",
    "dsh.tuning": "dsh.experiments.tuning",
    "dsh.plot": "dsh.experiments.plot",
    "dsh.demo": "dsh.experiments.demo",
    "dsh.unmapped": "dsh.experiments.obstacles",
    "dsh.ballroom": "dsh.experiments.ballroom",
    "dsh.backends": "dsh.experiments.runners",
    "dsh.backends.common": "dsh.experiments.runners.common",
    "dsh.backends.processes": "dsh.experiments.runners.processes",
    "dsh.backends.ray_tasks": "dsh.experiments.runners.ray_tasks",
}


def warn(old: str, new: str) -> None:
    """The DeprecationWarning of a name that moved, pointed at the code that named it."""
    warnings.warn(f"{old} moved to {new}: import it from there", DeprecationWarning, stacklevel=3)


def forward(old: str, new: str) -> Callable[[str], object]:
    """A module ``__getattr__`` for the old module ``old``: each name is ``new``'s, warned
    about; a name ``new`` lacks is the AttributeError Python raises."""

    def __getattr__(name: str) -> object:
        module = importlib.import_module(new)
        if name.startswith("__") or not hasattr(module, name):
            raise AttributeError(f"module {old!r} has no attribute {name!r}")
        warn(f"{old}.{name}", f"{new}.{name}")
        return getattr(module, name)

    return __getattr__


class _OldPaths(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports an old module of ``MODULES`` as an empty one that forwards to its new place."""

    def find_spec(
        self,
        fullname: str,
        path: Sequence[str] | None,
        target: types.ModuleType | None = None,
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname not in MODULES:
            return None
        # A package, so that the old submodules (dsh.robots.sim) import under it.
        return importlib.util.spec_from_loader(fullname, self, is_package=True)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> None:
        return None  # the default module

    def exec_module(self, module: types.ModuleType) -> None:
        new = MODULES[module.__name__]
        module.__doc__ = f"Deprecated: moved to {new}."
        module.__getattr__ = forward(module.__name__, new)  # type: ignore[method-assign]


def install() -> None:
    """Serve the old paths (once, from ``dsh/__init__``)."""
    if not any(isinstance(f, _OldPaths) for f in sys.meta_path):
        sys.meta_path.insert(0, _OldPaths())  # before a stale __pycache__ directory
