"""The layers of training/ (docs/architecture.md), from every import of every module (inside
functions and under TYPE_CHECKING too), the twin of tests/web/layers.test.ts:

    errors, jsonio, commandline  ←  data  ←  models  ←  ik, export, eval, chmm, retarget  ←  __main__

A module imports only its own layer or layers to its left; between the middle packages only
the imports in SIDEWAYS; no import circles."""

import ast
import functools
import graphlib
from pathlib import Path

from conftest import REPO

PACKAGE = REPO / "training"
# `base`: the package's own top-level modules (errors.py, jsonio.py, commandline.py, __init__.py)
RANK = {"base": 0, "data": 1, "models": 2, "ik": 3, "export": 3, "eval": 3, "chmm": 3, "retarget": 3, "__main__": 4}
SIDEWAYS = {  # the imports between packages of one rank that the code has, and why
    ("chmm", "export"): "the CHMM export writes through export/publish and export/fixtures",
    ("chmm", "eval"): "the Analyse panel's CHMMs are measured on other performers' clips as eval/performers reads them",
    ("eval", "export"): "the suite names results by export/publish's sha256",
    (
        "eval",
        "retarget",
    ): "other performers' clips are evaluated through the retargeter, as a user's clip reaches a model",
    ("ik", "export"): "the GP prior is published through export/publish",
    ("retarget", "export"): "the fixture rigs use export/fixtures and export/fixture_random",
}
UPWARD = {  # imports to a higher layer, module to module, and why
    (
        "training.data.dataset",
        "training.retarget.source",
    ): "prepare reads a clip in another up axis or unit as the retargeter does (upright_dataset_clip)",
}


def module_name(path: Path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def resolve(module: str, is_package: bool, node: ast.stmt) -> list[str]:
    """The project modules an import names: in training.eval.suite `from . import metrics` is
    training.eval.metrics, `from ..data.pose import decode` training.data.pose."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.split(".")[0] == "training"]
    base = module.split(".")[: None if is_package else -1]
    target = (
        ".".join(base[: len(base) - node.level + 1] + [node.module or ""]).strip(".") if node.level else node.module
    )
    if (target or "").split(".")[0] != "training":
        return []
    return sorted({f"{target}.{a.name}" if f"{target}.{a.name}" in MODULES else target for a in node.names})


def layer_of(module: str) -> str:
    parts = module.split(".")
    if module == "training.__main__":
        return "__main__"
    return "base" if len(parts) == 1 or (PACKAGE / f"{parts[1]}.py").exists() else parts[1]


@functools.cache
def edges() -> list[tuple[str, int, str, str]]:
    """(module, line, imported module, the module's file) of every project import."""
    return [
        (m, node.lineno, t, path.relative_to(REPO).as_posix())
        for m, path in MODULES.items()
        for node in ast.walk(ast.parse(path.read_text(), str(path)))
        if isinstance(node, (ast.Import, ast.ImportFrom))
        for t in resolve(m, path.name == "__init__.py", node)
        if t != m
    ]


def violation(module: str, line: int, target: str, file: str) -> str | None:
    a, b = layer_of(module), layer_of(target)
    what = f"{file}:{line} imports {target} (layer {b})"
    if target not in MODULES:
        return f"{what}: no such module under training/"
    if a not in RANK or b not in RANK:
        return f"{what}: {a if a not in RANK else b} is not a layer ({', '.join(RANK)})"
    if a == b or (module, target) in UPWARD:
        return None
    if RANK[b] > RANK[a]:
        return f"{what}: {a} may import only {', '.join(k for k in RANK if RANK[k] < RANK[a] or k == a)}"
    if RANK[b] == RANK[a] and (a, b) not in SIDEWAYS:
        return f"{what}: {a} and {b} sit side by side; only {', '.join(f'{x} → {y}' for x, y in SIDEWAYS)} are allowed"
    return None


def circle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle a → b → … → a, or None."""
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as error:
        return error.args[1][::-1]  # the sorter lists it against the import direction
    return None


def test_reads_the_imports_it_checks():
    assert len(edges()) > 200
    assert {layer_of(m) for m, *_ in edges()} == set(RANK)
    body = ast.parse(
        "from . import metrics\nfrom ..data.pose import decode\nimport training.errors\nimport numpy\n"
        "from .. import jsonio\nfrom .suite import TEST_STRIDE"
    ).body
    assert [resolve("training.eval.recipes", False, node) for node in body] == [
        ["training.eval.metrics"],
        ["training.data.pose"],
        ["training.errors"],
        [],
        ["training.jsonio"],
        ["training.eval.suite"],
    ]
    assert resolve("training.data", True, ast.parse("from .pose import decode").body[0]) == ["training.data.pose"]
    assert [layer_of(m) for m in ("training.jsonio", "training", "training.data.pose", "training.__main__")] == [
        "base",
        "base",
        "data",
        "__main__",
    ]
    assert circle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]


def test_every_import_goes_to_its_own_layer_or_one_to_its_left():
    broken = [v for e in edges() if (v := violation(*e)) is not None]
    assert not broken, "imports against the layers:\n" + "\n".join(broken)


def test_the_allowed_exceptions_are_still_used():
    stale = [
        f"SIDEWAYS {a} → {b}"
        for a, b in SIDEWAYS
        if not any((layer_of(m), layer_of(t)) == (a, b) for m, _, t, _ in edges())
    ]
    stale += [f"UPWARD {a} → {b}" for a, b in UPWARD if not any((m, t) == (a, b) for m, _, t, _ in edges())]
    assert not stale, "no module imports along these any more; remove them:\n" + "\n".join(stale)


def test_no_import_circle():
    graph: dict[str, set[str]] = {}
    for module, _, target, _ in edges():
        graph.setdefault(module, set()).add(target)
    assert circle(graph) is None, "an import circle: " + " → ".join(circle(graph))
