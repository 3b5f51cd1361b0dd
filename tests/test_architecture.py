"""The package's shape: no import cycles, declared layers that point one way (docs/architecture.md),
no borrowed private names.

Read from the source with ``ast`` (every import, including those inside functions), so the
test sees the dependencies a lazy import hides from ``sys.modules``.
"""

from __future__ import annotations

import ast
from pathlib import Path


PACKAGE = Path(__file__).resolve().parents[1] / "catr_fab"

MAX_LINES = 620  # "about 600": a file past this wants splitting by concept

#: The declared order of the packages (docs/architecture.md), lowest first: a module may import
#: its own package, the packages of its own layer's earlier entries never (siblings stay apart),
#: and any package of a lower layer.  The package root ``catr_fab`` (its public facade) is on top.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "tolerances", "check"),     # the base: the error root, named tolerances, Check
    ("design",),                           # the design model, loaded and validated
    ("physics",),                          # formulas on the design: sections, slits, statics
    ("fabrication",),                      # the cut pattern and its plan, from the design
    ("physics.fe", "mesh", "kinematics", "optimise"),  # FE and meshes of the cut, FK/IK, optimiser
    ("validation",),                       # checks, paper comparisons, bench expectations
    ("sweep",),                            # tolerance and design sweeps over the model
    ("io",),                               # formats: objects to bytes and back
    ("report",),                           # the HTML report and its figures
    ("pipeline",),                         # the build's stages
    ("cli",),                              # the command line
    ("__init__",),                         # the package root re-exports the public API
)

#: Who may read the paper's published numbers (they are data to compare with, not inputs).
PAPER_READERS = ("validation", "report", "pipeline", "cli")


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(path: Path, modules: dict[str, Path]) -> list[tuple[str, list[str]]]:
    """``(module imported, names taken from it)`` for every catr_fab import in a file."""
    out = []
    for node in ast.walk(ast.parse(path.read_text("utf-8"))):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names if a.name.startswith("catr_fab")]
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("catr_fab"):
            assert node.level == 0, f"{path}: relative import (the package uses absolute imports)"
            names = []
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                if sub in modules:          # `from catr_fab.physics import slit` imports a module
                    out.append((sub, []))
                else:
                    names.append(a.name)
            out.append((node.module, names))
    return out


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        deps = set()
        for mod, _ in _imports(path, modules):
            if mod in modules and mod != name:
                deps.add(mod)
        graph[name] = deps
    return graph


def _concern(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _layered_edges() -> list[tuple[str, str]]:
    """Every import between two catr_fab modules, ``from catr_fab import tolerances`` counted as
    an import of ``catr_fab.tolerances`` only, and ``__version__`` not counted (the root package
    is imported before any module of it anyway: reading its version climbs nothing)."""
    modules = _modules()
    edges = set()
    for name, path in modules.items():
        for mod, names in _imports(path, modules):
            if mod == name or mod not in modules or (mod == "catr_fab" and set(names) <= {"__version__"}):
                continue
            edges.add((name, mod))
    return sorted(edges)


#: Sub-packages that are a layer of their own (above their parent package's other modules).
LAYER_UNITS = ("physics.fe",)


def _unit(module: str) -> str:
    """The unit of :data:`LAYERS` a module belongs to: its package, or a :data:`LAYER_UNITS` entry."""
    rest = module.removeprefix("catr_fab.")
    return next((u for u in LAYER_UNITS if rest == u or rest.startswith(u + ".")), _concern(module))


def against_the_layers(edges, layers=LAYERS) -> list[str]:
    """The edges ``a -> b`` whose unit ``b`` is not below (or the same as) ``a``'s in ``layers``."""
    rank = {c: i for i, layer in enumerate(layers) for c in layer}
    bad = []
    for a, b in edges:
        ca, cb = _unit(a), _unit(b)
        unknown = [c for c in (ca, cb) if c not in rank]
        assert not unknown, f"package(s) {unknown} are not in LAYERS: give them a layer (and docs/architecture.md a paragraph)"
        if ca != cb and rank[cb] >= rank[ca]:
            bad.append(f"{a} -> {b}")
    return bad


def test_no_import_cycle():
    graph = _graph()
    # Package __init__ files re-export their own modules: an edge from a package to its child and
    # back is not a dependency cycle between concepts, so the walk ignores parent -> child edges.
    def deps(m):
        return {d for d in graph[m] if not d.startswith(m + ".")}

    state: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for d in sorted(deps(m)):
            if state.get(d) == 1:
                cycles.append(" -> ".join(stack[stack.index(d):] + [d]))
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert len(graph) > 50 and all(state.get(m) == 2 for m in graph)   # every module was walked
    assert cycles == [], "import cycles:\n" + "\n".join(cycles)


def test_only_the_report_draws():
    """matplotlib is imported in report/'s drawing modules only (docs/architecture.md)."""
    drawing = sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py") if "import matplotlib" in p.read_text("utf-8"))
    assert drawing and all(d.startswith("report/") for d in drawing), drawing


def test_matplotlib_is_set_up_in_one_place():
    """Only report/drawing.py picks the backend or the settings; nothing sets them globally, so a
    figure's bytes do not depend on what the same process drew before."""
    import re

    pattern = re.compile(r"rcParams|rc_context|matplotlib\.use\(|style\.(context|use)\(|\brc\(")
    hits = [f"{p.relative_to(PACKAGE)}:{i}" for p in PACKAGE.rglob("*.py") if p.name != "drawing.py"
            for i, line in enumerate(p.read_text("utf-8").splitlines(), 1) if pattern.search(line)]
    assert not hits, hits


#: What the report may read: the design's types, the check levels, the paper's published numbers
#: and its own drawing modules; the numbers it draws come computed from the build's stages.
REPORT_READS = ("catr_fab.design.model", "catr_fab.design.frozen", "catr_fab.check", "catr_fab.validation.paper", "catr_fab.report",
                # the figure cache's folder and its atomic writer: storage, no computation
                "catr_fab.io.cache", "catr_fab.io.atomic")


def test_the_report_renders_and_computes_nothing():
    """report/ imports no model, solver or geometry code: it draws what the stages computed (docs/architecture.md)."""
    bad = [f"{a} -> {b}" for a, b in _layered_edges() if _concern(a) == "report"
           and not any(b == r or b.startswith(r + ".") for r in REPORT_READS)]
    assert not bad, "\n".join(bad)


def test_no_module_imports_another_modules_private_names():
    modules = _modules()
    bad = []
    for name, path in modules.items():
        for mod, names in _imports(path, modules):
            if mod == name:
                continue
            bad += [f"{name}: from {mod} import {n}" for n in names if n.startswith("_") and not n.startswith("__")]
    assert not bad, "\n".join(bad)


def test_no_file_is_too_long():
    long = {str(p.relative_to(PACKAGE)): n for p in PACKAGE.rglob("*.py")
            if (n := len(p.read_text("utf-8").splitlines())) > MAX_LINES}
    assert not long, f"files over {MAX_LINES} lines: {long}"


def test_the_repository_refers_to_nothing_outside_it():
    """A clone has no SPEC.md or shared notes: code, docs and README cite the project's own docs."""
    root = PACKAGE.parent
    files = [*PACKAGE.rglob("*.py"), *PACKAGE.rglob("*.j2"), root / "README.md", *(root / "docs").rglob("*.md"),
             *(root / "tests").rglob("*.py"), *(root / "benchmarks").rglob("*.py")]
    needles = ("SPEC §", "SPEC.md", "LIBRARY-NOTES", "../shared")
    hits = []
    for f in files:
        if f == Path(__file__).resolve():
            continue
        for i, line in enumerate(f.read_text("utf-8").splitlines(), 1):
            if any(n in line for n in needles):
                hits.append(f"{f.relative_to(root)}:{i}: {line.strip()[:80]}")
    assert not hits, f"{len(hits)} references to files outside the repository, e.g.\n" + "\n".join(hits[:10])


def test_the_code_and_docs_cite_no_tracker_issue():
    """A clone has no issue tracker: code, docs and README cite a docs/ section instead."""
    import re

    root = PACKAGE.parent
    files = [*PACKAGE.rglob("*.py"), *PACKAGE.rglob("*.j2"), root / "README.md", *(root / "docs").rglob("*.md")]
    pattern = re.compile(r"\bissues? ?#?\d+", re.I)
    hits = [f"{f.relative_to(root)}:{i}: {line.strip()[:80]}" for f in files
            for i, line in enumerate(f.read_text("utf-8").splitlines(), 1) if pattern.search(line)]
    assert not hits, "\n".join(hits[:10])


def test_imports_follow_the_declared_layers():
    bad = against_the_layers(_layered_edges())
    assert not bad, "imports against the layers (tests/test_architecture.py LAYERS):\n" + "\n".join(bad)


def test_the_layer_check_fails_on_a_wrong_import():
    """Shown on edges made up for the purpose: physics reading validation, fabrication reading
    mesh (siblings of a layer do not import each other unless ordered), io reading the pipeline."""
    wrong = [("catr_fab.physics.statics", "catr_fab.validation.paper"),
             ("catr_fab.physics.sections", "catr_fab.fabrication.pattern"),
             ("catr_fab.physics.sections", "catr_fab.physics.fe.cell"),
             ("catr_fab.kinematics.fk", "catr_fab.mesh.build"),
             ("catr_fab.io.dxf", "catr_fab.pipeline.stages")]
    right = [("catr_fab.validation.paper", "catr_fab.physics.statics"),
             ("catr_fab.mesh.build", "catr_fab.fabrication.pattern"),
             ("catr_fab.pipeline.stages", "catr_fab.io.dxf"),
             ("catr_fab.physics.fe.cell", "catr_fab.physics.sections"),
             ("catr_fab.physics.fe.cell", "catr_fab.fabrication.pattern")]
    assert against_the_layers(wrong) == [f"{a} -> {b}" for a, b in wrong]
    assert against_the_layers(right) == []


def test_the_published_numbers_are_read_by_validation_and_the_report_only():
    bad = [f"{a} -> {b}" for a, b in _layered_edges()
           if b == "catr_fab.validation.paper" and _concern(a) not in PAPER_READERS]
    assert not bad, "\n".join(bad)


def test_every_package_has_its_paragraph_in_docs_architecture():
    """docs/architecture.md describes every package of catr_fab/ (and the layers hold them all)."""
    import re

    doc = (PACKAGE.parent / "docs" / "architecture.md").read_text("utf-8")
    described = set(re.findall(r"^- `([a-z_]+)`: ", doc, re.M))
    packages = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    modules = {p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__"}
    assert packages | modules == described, (f"no paragraph: {sorted((packages | modules) - described)}; "
                                             f"no such package: {sorted(described - (packages | modules))}")
    layered = {c for layer in LAYERS for c in layer} - {"__init__", *LAYER_UNITS}
    assert layered == packages | modules, sorted(layered ^ (packages | modules))


def test_every_file_is_written_by_the_one_writer():
    """Only catr_fab/io/atomic.py opens a file for writing (docs/architecture.md, io).  ``os.fdopen``
    is not opening a file: it wraps a descriptor already open (the FE solvers' pipes)."""
    import re

    pattern = re.compile(r"\.write_(bytes|text)\(|(?<!fd)open\([^)]*[\"'][wa]b?[\"']")
    hits = [f"{p.relative_to(PACKAGE)}:{i}: {line.strip()[:80]}" for p in PACKAGE.rglob("*.py")
            if p.name != "atomic.py" for i, line in enumerate(p.read_text("utf-8").splitlines(), 1)
            if pattern.search(line) and "def write_" not in line]
    assert not hits, "\n".join(hits)

