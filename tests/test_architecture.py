"""The package's layering, read from the source with ``ast`` (nothing is imported).

The layers (see the docstring of ``dostudy/__init__.py``), lowest first::

    foundation (errors, validation) < lti < models < synthesis < do < servo
        < simulation < studies < io < app

``app`` (``dostudy/app/`` and ``dostudy/__main__.py``) is the command-line application
(``python -m dostudy design CONFIG.toml``): the top layer, the one place outside ``io`` that
may import ``io`` (it writes the reports, recordings and exports through it).

A module may import its own layer and the layers below it.  Every import statement counts,
including those inside functions, ``try`` blocks and ``if TYPE_CHECKING:``; relative
imports are resolved against the importing module's package.  On top of the order:

* nothing outside ``dostudy/io/`` imports ``dostudy.io``, but the application layer ``app``;
* ``dostudy/lti/`` imports nothing of dostudy but ``lti`` itself, ``errors`` and
  ``validation``;
* ``dostudy.simulation`` imports nothing of dostudy but ``lti``, ``errors`` and ``validation``
  (it sits above ``servo`` in the order, but simulates any state-space loop: it must not
  need the servo, the DO or the synthesis);
* only ``dostudy/io/`` imports ``rerun`` or ``matplotlib``.

A further check keeps modules short: no module is longer than 600 lines unless its
docstring says why ("... longer than 600 lines because ...").
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

PACKAGE = "dostudy"
PACKAGE_DIR = Path(__file__).resolve().parent.parent / PACKAGE
REPO_DIR = PACKAGE_DIR.parent

#: Layers, lowest first; a module may import only its own layer and the ones before it.
LAYERS = ("foundation", "lti", "models", "synthesis", "do", "servo", "simulation", "studies", "io", "app")
RANK = {name: i for i, name in enumerate(LAYERS)}

#: First component below ``dostudy`` -> layer.  The root package (``dostudy/__init__.py``)
#: runs before any submodule, so it belongs to the foundation.
COMPONENT_LAYER = {
    None: "foundation",
    "errors": "foundation",
    "validation": "foundation",
    "lti": "lti",
    "models": "models",
    "synthesis": "synthesis",
    "do": "do",
    "servo": "servo",
    "simulation": "simulation",
    "studies": "studies",
    "io": "io",
    "app": "app",
    "__main__": "app",
}

#: Layers that may import only some of the layers below them: layer -> the others it may import.
RESTRICTED = {
    "lti": ("foundation",),
    "simulation": ("foundation", "lti"),
}

#: Layers besides ``io`` itself that may import ``dostudy.io``.
IO_IMPORTERS = ("io", "app")

#: Third-party packages only ``dostudy/io/`` may import.
IO_ONLY_DEPENDENCIES = ("rerun", "matplotlib")

MAX_LINES = 600
LONG_MODULE_REASON = "longer than 600 lines because"


@dataclass(frozen=True)
class Import:
    module: str  # importing module, e.g. "dostudy.lti.convert"
    target: str  # imported module, absolute, e.g. "dostudy.io.plotting" or "rerun.blueprint"
    path: Path
    lineno: int

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(REPO_DIR)}:{self.lineno}"


def module_files() -> list[Path]:
    return sorted(p for p in PACKAGE_DIR.rglob("*.py") if "__pycache__" not in p.parts)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO_DIR).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def is_package_module(name: str) -> bool:
    """Whether ``name`` (dotted, under dostudy) is a module or package in the source tree."""
    base = REPO_DIR.joinpath(*name.split("."))
    return base.with_suffix(".py").is_file() or base.is_dir()


def layer_of(name: str) -> str | None:
    """The layer of a dostudy module (None: a top-level name no layer claims)."""
    parts = name.split(".")
    assert parts[0] == PACKAGE, name
    return COMPONENT_LAYER.get(parts[1] if len(parts) > 1 else None)


def resolve_from(node: ast.ImportFrom, importer: str, is_package: bool) -> list[str]:
    """Absolute module names a ``from ... import ...`` statement imports."""
    if node.level:
        package = importer.split(".") if is_package else importer.split(".")[:-1]
        if node.level - 1 > len(package) - 1:
            raise AssertionError(f"{importer}: relative import beyond the top-level package")
        base = package[: len(package) - (node.level - 1)]
        source = ".".join(base + ([node.module] if node.module else []))
    else:
        source = node.module or ""
    if source.split(".")[0] != PACKAGE:
        return [source]
    targets = []
    for alias in node.names:
        # ``from ... import simulation`` imports a module; ``from .x import f`` a name of .x
        candidate = f"{source}.{alias.name}"
        targets.append(candidate if alias.name != "*" and is_package_module(candidate) else source)
    return targets


def collect_imports() -> list[Import]:
    imports: list[Import] = []
    for path in module_files():
        importer = module_name(path)
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):  # walks function bodies, try/except, if TYPE_CHECKING
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                targets = resolve_from(node, importer, path.name == "__init__.py")
            else:
                continue
            imports.extend(Import(importer, t, path, node.lineno) for t in dict.fromkeys(targets))
    return imports


IMPORTS = collect_imports()
INTERNAL = [i for i in IMPORTS if i.target.split(".")[0] == PACKAGE]


def report(rule: str, lines: list[str]) -> str:
    return f"{len(lines)} violation(s) of: {rule}\n  " + "\n  ".join(lines)


def test_the_source_tree_is_read():
    names = {module_name(p) for p in module_files()}
    assert {"dostudy.errors", "dostudy.lti.convert", "dostudy.io.plotting", "dostudy.simulation"} <= names
    # the reader sees relative, absolute-from-root and function-level imports
    pairs = {(i.module, i.target) for i in INTERNAL}
    assert ("dostudy.simulation", "dostudy.lti.convert") in pairs
    assert ("dostudy.studies.hdd.analyses", "dostudy.simulation") in pairs
    assert ("dostudy.studies.hdd.claims", "dostudy.synthesis.riccati") in pairs  # inside a function


def test_every_module_belongs_to_a_layer():
    unassigned = sorted(
        {
            f"{module_name(p)} ({p.relative_to(REPO_DIR)})"
            for p in module_files()
            if layer_of(module_name(p)) is None
        }
    )
    assert not unassigned, report("every module belongs to a layer (add it to COMPONENT_LAYER)", unassigned)


def test_layer_order():
    violations = []
    for imp in INTERNAL:
        a, b = layer_of(imp.module), layer_of(imp.target)
        if a is None:
            continue  # reported by test_every_module_belongs_to_a_layer
        if b is None:
            violations.append(
                f"{imp.module} -> {imp.target} (layer {a} imports an unlayered module) [{imp.where}]"
            )
        elif RANK[b] > RANK[a]:
            violations.append(
                f"{imp.module} -> {imp.target} (layer {a} may not import layer {b}) [{imp.where}]"
            )
    assert not violations, report(
        "a layer imports only itself and the layers below: " + " < ".join(LAYERS), violations
    )


def test_nothing_imports_io():
    violations = [
        f"{imp.module} -> {imp.target} (only dostudy.io and dostudy.app may import dostudy.io) [{imp.where}]"
        for imp in INTERNAL
        if layer_of(imp.target) == "io" and layer_of(imp.module) not in IO_IMPORTERS
    ]
    assert not violations, report("dostudy.io is imported by nothing in the package but the app", violations)


@pytest.mark.parametrize("layer", sorted(RESTRICTED))
def test_restricted_layers_import_only_what_they_need(layer):
    allowed = (layer, *RESTRICTED[layer])
    violations = [
        f"{i.module} -> {i.target} (layer {layer} may not import layer {layer_of(i.target)}) [{i.where}]"
        for i in INTERNAL
        if layer_of(i.module) == layer and layer_of(i.target) not in allowed
    ]
    assert not violations, report(
        f"dostudy.{layer} imports nothing of dostudy but {', '.join(RESTRICTED[layer])} "
        "(foundation = errors, validation)",
        violations,
    )


def test_only_io_imports_rerun_and_matplotlib():
    violations = [
        f"{imp.module} -> {imp.target} (only dostudy.io may import {imp.target.split('.')[0]}) [{imp.where}]"
        for imp in IMPORTS
        if imp.target.split(".")[0] in IO_ONLY_DEPENDENCIES and layer_of(imp.module) != "io"
    ]
    assert not violations, report("only dostudy.io imports " + " or ".join(IO_ONLY_DEPENDENCIES), violations)


@pytest.mark.parametrize(
    "importer, statement, expected",
    [
        ("dostudy.lti.convert", "from ..io import plotting", ["dostudy.io.plotting"]),
        ("dostudy.lti.convert", "from ..io.plotting import bode", ["dostudy.io.plotting"]),
        ("dostudy.studies.hdd.claims", "from ... import simulation", ["dostudy.simulation"]),
        ("dostudy.studies.hdd.claims", "from ...synthesis import riccati", ["dostudy.synthesis.riccati"]),
        ("dostudy.studies.hdd.claims", "from ...synthesis import design_q", ["dostudy.synthesis"]),
        ("dostudy.do.inverse", "from dostudy.servo.loop import servo_loop", ["dostudy.servo.loop"]),
        ("dostudy.do.inverse", "from dostudy import __version__", ["dostudy"]),
        ("dostudy.do.inverse", "from matplotlib import pyplot", ["matplotlib"]),
    ],
)
def test_relative_imports_resolve(importer, statement, expected):
    node = ast.parse(statement).body[0]
    assert resolve_from(node, importer, is_package=False) == expected
    # an __init__ is its own package: from .x means a submodule of the package itself
    init = ast.parse("from .loop import servo_loop").body[0]
    assert resolve_from(init, "dostudy.servo", is_package=True) == ["dostudy.servo.loop"]


def test_no_module_is_longer_than_600_lines_without_saying_why():
    too_long = []
    for path in module_files():
        text = path.read_text(encoding="utf-8")
        n = len(text.splitlines())
        docstring = " ".join((ast.get_docstring(ast.parse(text)) or "").split())
        if n > MAX_LINES and LONG_MODULE_REASON not in docstring:
            too_long.append(f"{path.relative_to(REPO_DIR)}: {n} lines")
    assert not too_long, report(
        f"modules longer than {MAX_LINES} lines say why in their docstring "
        f"('{LONG_MODULE_REASON} ...') or are split",
        too_long,
    )


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_uses(tree: ast.AST, importer: str | None, is_package: bool) -> list[tuple[int, str]]:
    """``(line, text)`` of every private name of another dostudy module this code reaches:
    ``from dostudy.x import _y`` and ``m._y`` with ``m`` bound by an import of a dostudy module.
    ``importer`` is the importing module (``None``: a notebook, which has no relative imports)."""
    found: list[tuple[int, str]] = []
    bound: dict[str, str] = {}  # local name -> dostudy module
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == PACKAGE:
                    bound[a.asname or a.name.split(".")[0]] = a.name if a.asname else PACKAGE
        elif isinstance(node, ast.ImportFrom):
            if node.level and importer is None:
                continue
            source = (resolve_from(ast.ImportFrom(module=node.module, names=[ast.alias(name="*")],
                                                  level=node.level), importer, is_package)[0]
                      if node.level else (node.module or ""))
            if source.split(".")[0] != PACKAGE or source == "__future__":
                continue
            for a in node.names:
                if _is_private(a.name):
                    found.append((node.lineno, f"from {source} import {a.name}"))
                elif is_package_module(f"{source}.{a.name}"):
                    bound[a.asname or a.name] = f"{source}.{a.name}"
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in bound and _is_private(node.attr) and bound[node.value.id] != importer):
            found.append((node.lineno, f"{node.value.id}.{node.attr} ({bound[node.value.id]})"))
    return found


def notebook_code(path: Path) -> str:
    """The code cells of a notebook, IPython magics and shell lines blanked (line numbers kept)."""
    import json

    cells = [c for c in json.loads(path.read_text(encoding="utf-8"))["cells"] if c["cell_type"] == "code"]
    lines = []
    for c in cells:
        for line in "".join(c["source"]).splitlines():
            lines.append("" if line.lstrip().startswith(("%", "!")) else line)
        lines.append("")
    return "\n".join(lines)


def test_no_private_name_crosses_a_module_boundary():
    """A module uses another module's public names only; private helpers shared between modules
    (the discrete Riccati route reached into six of the continuous one's) are made public where
    they live, so that a reader sees what the module offers."""
    bad = []
    for path in module_files():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for lineno, text in private_uses(tree, module_name(path), path.name == "__init__.py"):
            bad.append(f"{path.relative_to(REPO_DIR)}:{lineno}: {text}")
    assert not bad, report("no private name of another dostudy module is imported or used", bad)


def test_notebooks_use_public_names_and_the_installed_package():
    """The notebooks are narratives over the installed package: no private names, no ``sys.path``."""
    bad = []
    for path in sorted((REPO_DIR / "notebooks").glob("*.ipynb")):
        code = notebook_code(path)
        tree = ast.parse(code, filename=str(path))
        bad += [f"{path.name}: {text}" for _, text in private_uses(tree, None, False)]
        bad += [f"{path.name}: sys.path is changed" for node in ast.walk(tree)
                if isinstance(node, ast.Attribute) and node.attr == "path"
                and isinstance(node.value, ast.Name) and node.value.id in ("sys", "_sys")]
    assert not bad, report("notebooks import public dostudy names of the installed package only", bad)


@pytest.mark.parametrize(("code", "expected"), [
    ("from dostudy.studies.hdd import sampled\nsampled._base()",
     ["sampled._base (dostudy.studies.hdd.sampled)"]),
    ("from dostudy.studies.nss.designs import _plants", ["from dostudy.studies.nss.designs import _plants"]),
    ("import dostudy.synthesis.riccati as R\nR._mats(1)", ["R._mats (dostudy.synthesis.riccati)"]),
    ("from dostudy import errors as _errors\n_errors.DostudyError", []),
    ("import numpy as np\nnp._core", []),
    ("from dostudy.studies.hdd import sampled\nsampled.__doc__", []),
])
def test_the_private_name_rule_sees_imports_and_attributes(code, expected):
    assert [t for _, t in private_uses(ast.parse(code), None, False)] == expected


def import_cycles(edges: list[tuple[str, str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan) of an import graph."""
    graph: dict[str, set[str]] = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_inside_a_sub_package():
    """Modules of one sub-package import each other in one direction (imports inside functions
    count: a cycle dodged by a late import is still a cycle), so each can be read bottom-up."""
    edges = [(i.module, i.target) for i in INTERNAL
             if i.module != i.target and i.module.rsplit(".", 1)[0] == i.target.rsplit(".", 1)[0]]
    cycles = import_cycles(edges)
    assert not cycles, report("no import cycle between the modules of one sub-package",
                              [" <-> ".join(c) for c in cycles])


def test_the_cycle_finder_sees_a_cycle_of_three():
    assert import_cycles([("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]) == [["a", "b", "c"]]
    assert import_cycles([("a", "b"), ("b", "c")]) == []


def _compares_dt_with_zero_or_none(node: ast.AST) -> bool:
    """``<...>dt in (0, None)`` / ``not in``: the inline test of the time domain."""
    if not (isinstance(node, ast.Compare) and len(node.ops) == 1
            and isinstance(node.ops[0], (ast.In, ast.NotIn))):
        return False
    left, right = node.left, node.comparators[0]
    named_dt = (isinstance(left, ast.Attribute) and left.attr == "dt") or (isinstance(left, ast.Name)
                                                                           and left.id == "dt")
    consts = {c.value for c in getattr(right, "elts", []) if isinstance(c, ast.Constant)}
    return named_dt and isinstance(right, ast.Tuple) and {0, None} <= consts


def test_the_time_domain_is_asked_one_way():
    """``dostudy.lti.convert.is_discrete`` is the one test of "continuous or discrete"; an inline
    ``dt in (0, None)`` elsewhere is a second home (and reads ``dt=False`` or ``dt=True`` its own way)."""
    bad = []
    for path in module_files():
        if path.name == "convert.py" and path.parent.name == "lti":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        bad += [f"{path.relative_to(REPO_DIR)}:{n.lineno}" for n in ast.walk(tree)
                if _compares_dt_with_zero_or_none(n)]
    assert not bad, report("the time domain is asked through dostudy.lti.convert.is_discrete", bad)


@pytest.mark.parametrize(("code", "hit"), [("sys.dt not in (0, None)", True), ("dt in (0, None)", True),
                                           ("sys.dt in (None, 0)", True), ("dt in (1, 2)", False),
                                           ("x in (0, None)", False)])
def test_the_inline_time_domain_test_is_recognised(code, hit):
    assert _compares_dt_with_zero_or_none(ast.parse(code, mode="eval").body) is hit
