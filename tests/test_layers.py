"""The package's layers stay apart (README, "The pipeline"; cq_biharmonic/__init__.py).

* ``cq_biharmonic.core`` -- numpy, scipy, threadpoolctl, Triangle only: never OCP,
  CadQuery or build123d, nothing of the occt, patches or app layers;
* ``cq_biharmonic.occt`` and ``cq_biharmonic.patches`` -- OCP, but neither CadQuery
  nor build123d, nothing of the app layer;
* ``cq_biharmonic.app`` -- the only layer that may import CadQuery or build123d;
* ``cq_biharmonic.errors`` is shared by every layer, so it keeps to the core's rules;
  the package itself imports its public names on first use.

Checked twice: at run time, in a fresh interpreter (what really gets loaded,
transitively), and statically over every module's source (every import statement,
also inside functions, with relative imports resolved, and ``importlib.import_module``
/ ``__import__`` calls with a literal name), which also sees imports that only run
when a function is called.  Last, ``Workplane.fillHoles`` is there whichever of
CadQuery and cq_biharmonic is imported first.
"""
from __future__ import annotations

import ast
import importlib.util
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

_spec = importlib.util.find_spec("cq_biharmonic")
assert _spec is not None and _spec.origin is not None
#: The package under test: the one this interpreter imports (the subprocesses import
#: it from the same place).
PKG = Path(_spec.origin).resolve().parent
ROOT = PKG.parent

HAVE_CADQUERY = importlib.util.find_spec("cadquery") is not None
needs_cadquery = pytest.mark.skipif(not HAVE_CADQUERY,
                                    reason="CadQuery is not installed (build123d-only environment)")


def _is_cad(top: str) -> bool:
    return top.startswith(("cadquery", "build123d"))


def _is_ocp(top: str) -> bool:
    return top == "OCP"


# --------------------------------------------------------------------------- run time


def run_python(code: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT, env=env)


#: Runs ``statement`` in a fresh interpreter with a finder that notes, for each
#: forbidden top-level module, the first import of it (the importing files and lines),
#: then prints what sys.modules holds as JSON.
_PROBE = '''
import importlib, json, pkgutil, sys, traceback

FORBIDDEN = {forbidden!r}

def forbidden(name):
    top = name.partition(".")[0]
    return any(top == f if f == "OCP" else top.startswith(f) for f in FORBIDDEN)

first = {{}}

class Spy:
    """Notes who imports a forbidden module; finds nothing itself."""
    def find_spec(self, name, path=None, target=None):
        top = name.partition(".")[0]
        if forbidden(name) and top not in first:
            stack = [f for f in traceback.extract_stack()[:-1]
                     if not f.filename.startswith("<") and "importlib" not in f.filename]
            first[top] = [f"{{f.filename}}:{{f.lineno}}: {{f.line}}" for f in stack[-6:]]
        return None

at_startup = sorted(m for m in sys.modules if forbidden(m))
sys.meta_path.insert(0, Spy())
imported = []
{statement}
print("PROBE" + json.dumps({{"at_startup": at_startup, "imported": imported, "first": first,
                              "loaded": sorted(m for m in sys.modules if forbidden(m))}}))
'''

def import_layer(layer: str) -> str:
    """``import cq_biharmonic.<layer>`` and then every module of it, found by pkgutil."""
    return f"""
import cq_biharmonic.{layer}
imported.append("cq_biharmonic.{layer}")
for info in pkgutil.walk_packages(cq_biharmonic.{layer}.__path__, "cq_biharmonic.{layer}."):
    importlib.import_module(info.name)
    imported.append(info.name)
"""


def probe(statement: str, forbidden: tuple[str, ...]) -> dict:
    code = _PROBE.format(forbidden=forbidden, statement=textwrap.dedent(statement))
    p = run_python(code)
    assert p.returncode == 0, f"the probe failed (exit {p.returncode}):\n{p.stdout}\n{p.stderr}"
    line = [x for x in p.stdout.splitlines() if x.startswith("PROBE")][-1]
    return json.loads(line[len("PROBE"):])


def assert_nothing_forbidden(what: str, res: dict) -> None:
    if not res["loaded"]:
        return
    tops: dict[str, int] = {}
    for m in res["loaded"]:
        tops[m.partition(".")[0]] = tops.get(m.partition(".")[0], 0) + 1
    lines = [f"{what} loaded " + ", ".join(f"{t} ({n} modules)" for t, n in sorted(tops.items()))]
    if res["at_startup"]:
        lines.append(f"(already loaded at interpreter startup, before any import of the package: "
                     f"{', '.join(res['at_startup'])} -- a .pth file or sitecustomize?)")
    for top, stack in res["first"].items():
        lines.append(f"first import of {top} from:")
        lines += [f"    {s}" for s in stack]
    pytest.fail("\n".join(lines), pytrace=False)


def test_core_loads_no_ocp_cadquery_build123d():
    res = probe(import_layer("core"), ("OCP", "cadquery", "build123d"))
    # every module of the core was imported, not just its empty __init__
    core_files = {p.stem for p in (PKG / "core").glob("*.py") if p.stem != "__init__"}
    assert core_files and core_files <= {m.rpartition(".")[2] for m in res["imported"]}, res["imported"]
    assert_nothing_forbidden("import cq_biharmonic.core and its modules", res)


def test_package_import_is_lazy():
    """``import cq_biharmonic`` loads neither OCP nor CadQuery nor build123d."""
    res = probe("import cq_biharmonic\nimported.append('cq_biharmonic')", ("OCP", "cadquery", "build123d"))
    assert_nothing_forbidden("import cq_biharmonic", res)


def test_errors_loads_nothing_heavy():
    res = probe("from cq_biharmonic.errors import FillError", ("OCP", "cadquery", "build123d"))
    assert_nothing_forbidden("from cq_biharmonic.errors import FillError", res)


@pytest.mark.parametrize("layer", ["occt", "patches"])
def test_occt_and_patches_load_no_cadquery_build123d(layer):
    res = probe(import_layer(layer), ("cadquery", "build123d"))
    assert len(res["imported"]) > 1, res["imported"]
    assert_nothing_forbidden(f"import cq_biharmonic.{layer} and its modules", res)


# --------------------------------------------------------------------------- static


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _resolve(module: str | None, level: int, importer: str, is_package: bool) -> str:
    """The absolute name of ``from <level dots><module> import ...`` in ``importer``."""
    if level == 0:
        return module or ""
    base = importer.split(".") if is_package else importer.split(".")[:-1]
    if level > 1:
        base = base[:-(level - 1)]
    return ".".join(base + ([module] if module else []))


def _literal_module(call: ast.Call) -> str | None:
    """The module named by ``importlib.import_module("...")`` or ``__import__("...")``
    (an f-string by its literal start, as in ``f"OCP.{name}"``), else None."""
    f = call.func
    name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
    if name not in ("import_module", "__import__") or not call.args:
        return None
    arg = call.args[0]
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        lit = arg.value
    elif isinstance(arg, ast.JoinedStr) and arg.values and isinstance(arg.values[0], ast.Constant):
        lit = str(arg.values[0].value)
        lit = lit.rpartition(".")[0]              # f"OCP.{x}" -> OCP; f"cad{x}" -> unknown
    else:
        return None
    return lit if lit and not lit.startswith(".") else None


def imports_of(path: Path, root: Path) -> list[tuple[int, str, str]]:
    """(line, imported name, source text) for every import in the file, at any depth.

    ``from M import a, b`` gives ``M.a`` and ``M.b`` (each a submodule or a name of M:
    either way it comes from M); a literal name given to ``importlib.import_module``
    or ``__import__`` counts as an import."""
    src = path.read_text(encoding="utf-8")
    tree = ast.parse(src, filename=str(path))
    me, is_package = module_name(path, root), path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            text = ast.get_source_segment(src, node)
            out += [(node.lineno, a.name, text) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            text = ast.get_source_segment(src, node)
            base = _resolve(node.module, node.level, me, is_package)
            out += [(node.lineno, f"{base}.{a.name}" if a.name != "*" else base, text) for a in node.names]
        elif isinstance(node, ast.Call) and (lit := _literal_module(node)):
            out.append((node.lineno, lit, ast.get_source_segment(src, node)))
    return sorted(out)


def _lazy_names() -> dict[str, str]:
    """The package's lazily imported public names -> their modules (``cq_biharmonic._LAZY``)."""
    tree = ast.parse((PKG / "__init__.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "_LAZY" for t in node.targets):
            return ast.literal_eval(node.value)
    return {}


LAZY = _lazy_names()


def canonical(name: str) -> str:
    """Where an imported name of the package really lives: ``cq_biharmonic.files`` is
    ``cq_biharmonic.app.files``; ``cq_biharmonic.fill_holes`` is imported from app.api."""
    parts = name.split(".")
    if parts[0] != "cq_biharmonic" or len(parts) < 2:
        return name
    if parts[1] == "files":
        return ".".join(["cq_biharmonic", "app", *parts[1:]])
    if parts[1] in LAZY:
        return ".".join(["cq_biharmonic", LAZY[parts[1]], *parts[1:]])
    return name


def layer_of(path: Path, pkg: Path) -> str:
    """core, occt, patches or app for the subpackages' modules; errors; top for the rest."""
    rel = path.relative_to(pkg).parts
    if len(rel) > 1:
        return rel[0]
    return "errors" if rel[0] == "errors.py" else "top"


def violation(layer: str, name: str) -> str | None:
    """Why a module of ``layer`` may not import ``name``, or None."""
    name = canonical(name)
    parts = name.split(".")
    top, inner = parts[0], (parts[1] if parts[0] == "cq_biharmonic" and len(parts) > 1 else None)
    if _is_cad(top) and layer != "app":
        return f"only cq_biharmonic/app/ may import {top}"
    if layer in ("core", "errors"):
        if _is_ocp(top):
            return f"the {layer} module must not import OCP (numpy/scipy/threadpoolctl/triangle only)"
        if inner in ("occt", "patches", "app"):
            return f"the {layer} module must not import from the {inner} layer"
    if layer in ("occt", "patches") and inner == "app":
        return f"the {layer} layer must not import from the app layer"
    return None


def package_files(pkg: Path = PKG) -> list[Path]:
    return sorted(pkg.rglob("*.py"))


def find_violations(files, pkg: Path = PKG) -> list[str]:
    """One line per forbidden import: file:line: `the import` imports what: why."""
    bad = []
    for path in files:
        layer = layer_of(path, pkg)
        for line, name, text in imports_of(path, pkg.parent):
            why = violation(layer, name)
            if why:
                bad.append(f"{path.relative_to(pkg.parent)}:{line}: `{text}` imports {canonical(name)}: {why}")
    return bad


def test_layout_is_what_this_test_expects():
    layers = {layer_of(p, PKG) for p in package_files()}
    assert {"core", "occt", "patches", "app", "errors", "top"} <= layers, layers
    for layer in ("core", "occt", "patches", "app"):
        assert len(list((PKG / layer).glob("*.py"))) > 1, layer


def test_static_layer_imports():
    """Every import statement of every module, functions' imports included."""
    bad = find_violations(package_files())
    if bad:
        pytest.fail("imports across the layers:\n" + "\n".join(bad), pytrace=False)


#: file of a fake package -> (its source, what the check must say about it; None: nothing)
FAKE_PACKAGE = {
    "core/a.py": ("def f():\n    from ..occt.compat import shapes\n", "occt layer"),
    "core/b.py": ("import OCP.TopAbs\n", "must not import OCP"),
    "core/c.py": ("from OCP.gp import gp_Pnt\n", "must not import OCP"),
    "core/d.py": ("from .. import fill_holes\n", "app layer"),
    "core/e.py": ("from cq_biharmonic import files\n", "app layer"),
    "core/f.py": ("import importlib\nimportlib.import_module(f'OCP.{1}')\n", "must not import OCP"),
    "core/g.py": ("from ..patches.patch import Ribbon\n", "patches layer"),
    "occt/h.py": ("from ..app.api import fill_holes\n", "app layer"),
    "patches/i.py": ("class P:\n    def m(self):\n        import cadquery as cq\n", "only cq_biharmonic/app/"),
    "occt/j.py": ("from build123d import Box\n", "only cq_biharmonic/app/"),
    "errors.py": ("from .occt import compat\n", "occt layer"),
    "__init__.py": ("import cadquery\n", "only cq_biharmonic/app/"),
    "core/__init__.py": ("from . import mesh\n", None),
    "core/ok.py": ("import numpy\nfrom ..errors import FillError\nfrom .mesh import Mesh\n", None),
    "occt/ok.py": ("from OCP.TopAbs import TopAbs_FACE\nfrom ..core.fit import Surface\n", None),
    "patches/ok.py": ("from ..occt.face import make_face\nfrom .. import Ribbon\n", None),
    "app/ok.py": ("import cadquery\nfrom build123d import Box\nfrom ..occt import compat\n", None),
}


@pytest.mark.parametrize("rel", sorted(FAKE_PACKAGE))
def test_static_check_flags_violations(tmp_path, rel):
    """The static check itself, on a fake package: relative and nested imports too."""
    pkg = tmp_path / "cq_biharmonic"
    src, expect = FAKE_PACKAGE[rel]
    (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
    (pkg / rel).write_text(src)
    bad = find_violations([pkg / rel], pkg)
    if expect is None:
        assert not bad, bad
    else:
        assert len(bad) == 1 and expect in bad[0] and bad[0].startswith(f"cq_biharmonic/{rel}:"), bad


# --------------------------------------------------------------------------- Workplane.fillHoles

_CHECK_METHOD = """
import sys
import cadquery
m = getattr(cadquery.Workplane, "fillHoles", None)
assert m is not None, "cadquery.Workplane has no fillHoles"
assert m.__module__ == "cq_biharmonic.app.adapters", m.__module__
from cq_biharmonic.app.hook import CadQueryHook
assert not any(isinstance(f, CadQueryHook) for f in sys.meta_path), "the import hook is still installed"
print("OK")
"""


@needs_cadquery
@pytest.mark.parametrize("first", [
    "import cq_biharmonic\nassert 'cadquery' not in sys.modules",
    "import cq_biharmonic\nfrom cadquery.occ_impl.shapes import Shape",     # a submodule first
    "import cadquery\nassert not hasattr(cadquery.Workplane, 'fillHoles')\nimport cq_biharmonic",
], ids=["package-then-cadquery", "package-then-cadquery-submodule", "cadquery-then-package"])
def test_workplane_fillholes_registered(first):
    p = run_python("import sys\n" + first + "\n" + _CHECK_METHOD)
    if p.returncode != 0 or not p.stdout.strip().endswith("OK"):
        pytest.fail(f"exit {p.returncode}\n{p.stdout}\n{p.stderr}", pytrace=False)
