"""Register ``Workplane.fillHoles`` when CadQuery is imported, without importing it.

Importing CadQuery takes most of a second; a build123d or OCP user should not pay for
it, so ``import cq_biharmonic`` only puts a finder on ``sys.meta_path`` that waits for
``cadquery`` to be imported (by anyone) and then adds the method.  The finder asks the
other finders for CadQuery's module spec and wraps its loader; it removes itself once
CadQuery has been imported (``importlib.util.find_spec`` alone does not fire it).
"""
from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any


class _Loader(importlib.abc.Loader):
    def __init__(self, inner: Any) -> None:
        self.inner = inner

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self.inner.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        self.inner.exec_module(module)
        uninstall()
        from .adapters import register_cadquery
        register_cadquery()


class CadQueryHook(importlib.abc.MetaPathFinder):
    """A meta-path finder that wraps CadQuery's loader to register the Workplane method."""

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if fullname != "cadquery":
            return None
        spec = None
        for finder in [f for f in sys.meta_path if not isinstance(f, CadQueryHook)]:
            find = getattr(finder, "find_spec", None)
            spec = find(fullname, path, target) if find is not None else None
            if spec is not None:
                break
        if spec is None or spec.loader is None:
            return spec
        spec.loader = _Loader(spec.loader)
        return spec


def install() -> None:
    """Put the hook first on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, CadQueryHook) for f in sys.meta_path):
        sys.meta_path.insert(0, CadQueryHook())


def uninstall() -> None:
    sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, CadQueryHook)]
