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
