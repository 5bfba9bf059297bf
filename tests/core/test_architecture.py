"""Checks of the package's shape (issue #15, docs/architecture.md): each one reads the source
and can fail.

(a) no import cycle in ``freecad_origami`` — every module parsed with ``ast``, imports inside
    functions included, relative imports resolved; strongly connected components of the graph;
(b) no module over 900 lines (the package's and ``benchmarks/``'s);
(c) no citation of a document outside the repository;
(d) at most 80 bare float literals ``1e-N`` / ``N.Ne-N`` outside ``tolerances.py``;
(e) ``core/``, ``io/``, ``fabrication/`` never import FreeCAD; ``app/`` never imports ``gui/``.

What counts, decided here once:

* An import edge goes from a module to the module it names: ``from . import x`` points to
  the submodule ``x`` when there is one, otherwise to the package's ``__init__``;
  ``from .m import name`` points to ``m`` (and to ``m.name`` when that is a submodule).
  The implicit import of parent packages is not an edge (every ``__init__`` that re-exports
  its submodules would otherwise be a cycle with each of them).
* Literals (d) are counted with :mod:`tokenize`: only NUMBER tokens, i.e. values the code
  computes with. Comments and docstrings (STRING tokens) do not count — they explain a
  value, they do not decide one. (Issue #15 counted 251 with ``grep``, which also sees
  comments and docstrings; the target of 80 is applied to the stricter-to-meet code count.)
* Citations (c) are searched in every text file of ``freecad_origami/``, ``tests/``,
  ``benchmarks/`` and ``scripts/`` (this file excepted: it has to spell the patterns). The
  project's data folder ``../shared/data`` and its tools are inputs the tests read, not
  documents, and may be named; ``../shared/docs`` may not. A citation of a ``docs/*.md``
  file of the repository must name a file that exists and, with ``§N``, a section that
  exists in it.
"""
import ast
import io
import os
import re
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PKG = ROOT / "freecad_origami"
PKG_NAME = "freecad_origami"
MAX_LINES = 900
MAX_LITERALS = 80



def _modules():
    """{dotted module name: path} of every module of the package."""
    out = {}
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _is_package(path):
    return path.name == "__init__.py"


def _resolve(module, path, node, modules):
    """Modules of the package that the import ``node`` inside ``module`` names."""
    targets = []
    if isinstance(node, ast.Import):
        for alias in node.names:
            name = alias.name
            # "import a.b.c" binds a but loads a.b.c: the edge goes to the deepest module
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name.startswith(PKG_NAME):
                targets.append(name)
        return targets
    # ImportFrom
    if node.level:
        base = module.split(".") if _is_package(path) else module.split(".")[:-1]
        if node.level > 1:
            base = base[:len(base) - (node.level - 1)]
        prefix = ".".join(base)
        target = f"{prefix}.{node.module}" if node.module else prefix
    else:
        target = node.module or ""
    if not target.startswith(PKG_NAME):
        return targets
    for alias in node.names:
        sub = f"{target}.{alias.name}"
        if sub in modules:
            targets.append(sub)
        else:
            name = target
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name:
                targets.append(name)
    return targets


def import_graph():
    """{module: {(imported module, line)}} over every import statement, local ones included."""
    modules = _modules()
    graph = {}
    for module, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        edges = set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for t in _resolve(module, path, node, modules):
                    if t != module:
                        edges.add((t, node.lineno))
        graph[module] = edges
    return graph


def strongly_connected_components(graph):
    """Tarjan's algorithm (iterative); components of more than one module, sorted."""
    index, low, on_stack, stack, comps = {}, {}, set(), [], []
    counter = [0]
    succ = {m: sorted({t for t, _ in e if t in graph}) for m, e in graph.items()}
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(succ[root]))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            advanced = False
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(succ[w])))
                    advanced = True
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    comps.append(sorted(comp))
    return sorted(comps)


def _describe_cycle(comp, graph):
    lines = []
    for m in comp:
        for t, line in sorted(graph[m]):
            if t in comp:
                lines.append(f"    {m}:{line} -> {t}")
    return "\n".join(lines)


# ---- the checker's own tests (these always run) ------------------------------------------

def test_scc_finds_a_planted_cycle_and_nothing_else():
    g = {"a": {("b", 1)}, "b": {("c", 2)}, "c": {("a", 3)}, "d": {("a", 4)}, "e": set(),
         "f": {("f", 5)}}
    assert strongly_connected_components(g) == [["a", "b", "c"]]


def test_relative_imports_resolve(tmp_path):
    modules = {"freecad_origami": PKG / "__init__.py",
               "freecad_origami.core": PKG / "core" / "__init__.py",
               "freecad_origami.core.folding": PKG / "core" / "folding.py",
               "freecad_origami.core.analysis": PKG / "core" / "analysis.py",
               "freecad_origami.tolerances": PKG / "tolerances.py"}
    src = ("def f():\n    from . import analysis\n"
           "from .. import tolerances as tol\nfrom .analysis import x\nimport numpy\n")
    tree = ast.parse(src)
    got = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            got.update(_resolve("freecad_origami.core.folding", modules[
                "freecad_origami.core.folding"], node, modules))
    assert got == {"freecad_origami.core.analysis", "freecad_origami.tolerances"}


def test_the_graph_sees_function_local_imports():
    graph = import_graph()
    assert len(graph) > 50
    assert sum(len(e) for e in graph.values()) > 100
    # core/solver.py imports sparse_spd at module level; the graph must hold that edge
    assert any(t == "freecad_origami.core.sparse_spd" for t, _ in graph["freecad_origami.core.solver"])


# ---- (a) no import cycle -----------------------------------------------------------------

def test_no_import_cycle():
    graph = import_graph()
    comps = strongly_connected_components(graph)
    assert not comps, "import cycles (function-local imports included):\n" + "\n".join(
        f"  {' <-> '.join(c)}\n{_describe_cycle(c, graph)}" for c in comps)


# ---- (b) module size ---------------------------------------------------------------------

BENCH = ROOT / "benchmarks"


def _module_lines():
    paths = sorted(PKG.rglob("*.py")) + sorted(BENCH.rglob("*.py"))
    return {str(p.relative_to(ROOT)): len(p.read_text(encoding="utf-8").splitlines())
            for p in paths}


def test_module_size_check_covers_the_benchmarks():
    lines = _module_lines()
    assert "benchmarks/run.py" in lines and "freecad_origami/core/solver.py" in lines


def test_no_module_over_900_lines():
    big = {p: n for p, n in _module_lines().items() if n > MAX_LINES}
    assert not big, f"modules over {MAX_LINES} lines:\n" + "\n".join(
        f"  {p}: {n}" for p, n in sorted(big.items(), key=lambda kv: -kv[1]))


# ---- (c) citations -----------------------------------------------------------------------

OUTSIDE = [
    re.compile(r"method-notes"),
    re.compile(r"freecad-notes"),
    re.compile(r"design-review"),
    re.compile(r"(?<![\w/])formats\.md"),        # docs/formats.md is the repository's own
    re.compile(r"(?<![\w/])architecture\.md"),   # docs/architecture.md likewise
    re.compile(r"\bpitfalls? \d", re.IGNORECASE),  # the notes' numbering; docs/method.md §14.N is ours
    re.compile(r"shared/docs"),
    re.compile(r"\.\./shared/(?!data\b|tools\b)\w"),
    re.compile(r"paper\.md"),
]
DOCS_CITATION = re.compile(r"docs/([\w-]+\.md)(?:\W{0,3}(§\s?[\d.]*\d))?")
SCAN_DIRS = ("freecad_origami", "tests", "benchmarks", "scripts")
TEXT_EXT = {".py", ".sh", ".md", ".txt", ".cfg", ".toml", ".ini", ".cjs", ".js", ".json", ""}


def _scanned_files():
    me = Path(__file__).resolve()
    for d in SCAN_DIRS:
        for path in sorted((ROOT / d).rglob("*")):
            if not path.is_file() or path.resolve() == me or path.suffix not in TEXT_EXT:
                continue
            if any(part in (".venv", "__pycache__", "node_modules") for part in path.parts):
                continue
            if path.stat().st_size > 2_000_000:
                continue
            yield path


def _sections(doc):
    """Section numbers ('6', '14.9', …) of a docs/ markdown file: '## 6. …', '### 14.9 …'."""
    nums = set()
    for line in doc.read_text(encoding="utf-8").splitlines():
        m = re.match(r"#{1,6}\s+(\d+(?:\.\d+)*)\.?\s", line)
        if m:
            nums.add(m.group(1))
    return nums


def find_citations(also=()):
    """(citations of documents outside the repository, citations of docs/ that do not resolve).
    ``also``: more files searched for unresolved docs/ citations only."""
    outside, unresolved = [], []
    sections = {}
    extra = [Path(p) for p in also]
    for path in list(_scanned_files()) + extra:
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        for no, line in enumerate(text.splitlines(), 1):
            where = f"{path.relative_to(ROOT)}:{no}"
            for pat in OUTSIDE if path not in extra else ():
                m = pat.search(line)
                if m:
                    outside.append(f"{where}: {m.group(0)!r} in {line.strip()[:100]!r}")
            for m in DOCS_CITATION.finditer(line):
                doc = ROOT / "docs" / m.group(1)
                if not doc.is_file():
                    unresolved.append(f"{where}: docs/{m.group(1)} is not in the repository")
                    continue
                if m.group(2):
                    num = m.group(2).lstrip("§ ").rstrip(".")
                    secs = sections.setdefault(doc, _sections(doc))
                    if num not in secs:
                        unresolved.append(f"{where}: docs/{m.group(1)} has no section §{num}")
    return outside, unresolved


def find_outside_citations():
    outside, unresolved = find_citations()
    return outside + unresolved


def test_citation_patterns_catch_what_they_must():
    hits = ["see method-notes §6.2", "(pitfall 9: try", "freecad-notes, 'x'",
            "palette (``formats.md``)", "../shared/docs/paper.md"]
    for h in hits:
        assert any(p.search(h) for p in OUTSIDE), h
    for ok in ["docs/formats.md §2", "docs/architecture.md", "../shared/data/external",
               "paper Eq. 11", "docs/method.md §14.9"]:
        assert not any(p.search(ok) for p in OUTSIDE), ok


def test_citations_of_docs_resolve():
    """Every ``docs/X.md [§N]`` cited by the code, the README or docs/ itself names a file and
    a section that exist."""
    _, unresolved = find_citations(also=[ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))])
    assert not unresolved, "citations of docs/ that do not resolve:\n" + "\n".join(
        "  " + b for b in unresolved)


def test_no_citation_outside_the_repository():
    bad = find_outside_citations()
    assert not bad, f"{len(bad)} citations of documents the repository does not hold:\n" + \
        "\n".join("  " + b for b in bad)


# ---- (d) bare tolerance literals ---------------------------------------------------------

LITERAL = re.compile(r"^(\d+(\.\d*)?|\.\d+)[eE]-\d+$")


def count_literals(source):
    """Number of NUMBER tokens of the form 1e-N / N.Ne-N (comments, docstrings excluded)."""
    n = 0
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.NUMBER and LITERAL.match(tok.string.replace("_", "")):
            n += 1
    return n


def literal_counts():
    out = {}
    for path in sorted(PKG.rglob("*.py")):
        if path.name == "tolerances.py" and path.parent == PKG:
            continue
        n = count_literals(path.read_text(encoding="utf-8"))
        if n:
            out[str(path.relative_to(ROOT))] = n
    return out


def test_literal_counter_counts_code_only():
    src = ('"""doc 1e-9 here"""\nx = 1e-9  # 1e-12 in a comment\ny = 2.5e-3 + 3e5 + 0.001 '
           '+ 1E-7\ns = "1e-6"\n')
    assert count_literals(src) == 3


def test_at_most_80_tolerance_literals_outside_tolerances_py():
    counts = literal_counts()
    total = sum(counts.values())
    assert total <= MAX_LITERALS, (
        f"{total} bare 1e-N literals outside tolerances.py (at most {MAX_LITERALS}):\n"
        + "\n".join(f"  {p}: {n}" for p, n in sorted(counts.items(), key=lambda kv: -kv[1])))


# ---- (e) layers --------------------------------------------------------------------------

FREECAD_MODULES = {"FreeCAD", "FreeCADGui", "Part", "Mesh", "Import", "pivy", "PySide",
                   "PySide2", "PySide6"}


def _top_level_imports(path):
    """(name, line) of every absolute module named by an import in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, node.lineno
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module, node.lineno


def test_math_layers_never_import_freecad():
    bad = []
    for layer in ("core", "io", "fabrication"):
        for path in sorted((PKG / layer).rglob("*.py")):
            for name, line in _top_level_imports(path):
                if name.split(".")[0] in FREECAD_MODULES:
                    bad.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert not bad, "FreeCAD imported below app/:\n" + "\n".join("  " + b for b in bad)


def test_app_never_imports_gui():
    graph = import_graph()
    bad = [f"{m}:{line} -> {t}" for m, edges in graph.items()
           if m.startswith(f"{PKG_NAME}.app") for t, line in edges
           if t.startswith(f"{PKG_NAME}.gui")]
    bad += [f"{path.relative_to(ROOT)}:{line} imports {name}"
            for path in sorted((PKG / "app").rglob("*.py"))
            for name, line in _top_level_imports(path)
            if name.split(".")[0] in {"FreeCADGui", "pivy"}]
    assert not bad, "app/ imports the GUI:\n" + "\n".join("  " + b for b in bad)


# ---- tolerances.py itself ----------------------------------------------------------------

TOLERANCES = PKG / "tolerances.py"
CONSTANT = re.compile(r"^([A-Z][A-Z0-9_]*)\s*(:[^=]*)?=")


def tolerance_blocks(source):
    """[(name, line, domain header or None, has a reason comment)] for every module-level
    UPPER_CASE assignment. A run of constants directly under one comment shares it."""
    out, header = [], None
    lines = source.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("# ----"):
            header = line.strip("# -").strip() or None
            continue
        m = CONSTANT.match(line)
        if not m:
            continue
        j, reason = i - 1, "#" in line.split("=", 1)[1]
        while j >= 0 and not reason:
            above = lines[j].strip()
            if above.startswith("#") and not above.startswith("# ----"):
                reason = True
            elif not (CONSTANT.match(lines[j]) or lines[j].startswith((" ", ")", "]", "}"))):
                break
            j -= 1
        out.append((m.group(1), i + 1, header, reason))
    return out


def test_tolerance_block_parser():
    src = ("EPS = 1\n# ---- RANK\n#: why\nA = 1\nB = 2\n\nC = 3\nD = 4  # why\n"
           "#: why\nE = max(\n    1, 2)\nF = 5\n")
    got = {n: (h, r) for n, _, h, r in tolerance_blocks(src)}
    assert got == {"EPS": (None, False), "A": ("RANK", True), "B": ("RANK", True),
                   "C": ("RANK", False), "D": ("RANK", True), "E": ("RANK", True),
                   "F": ("RANK", True)}


def test_every_tolerance_has_a_domain_and_a_reason():
    bad = [f"tolerances.py:{line}: {name}" + ("" if header else " is under no '# ---- DOMAIN' header")
           + ("" if reason else " has no comment saying why")
           for name, line, header, reason in tolerance_blocks(TOLERANCES.read_text(encoding="utf-8"))
           if not (header and reason)]
    assert not bad, "tolerances without a domain or a reason:\n" + "\n".join("  " + b for b in bad)


def test_no_tolerance_is_defined_twice():
    """Blocks appended by different branches must not redefine a name (the later one would
    silently win)."""
    tree = ast.parse(TOLERANCES.read_text(encoding="utf-8"))
    seen, dup = {}, []
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else \
            [node.target] if isinstance(node, ast.AnnAssign) else []
        for t in targets:
            if isinstance(t, ast.Name):
                if t.id in seen:
                    dup.append(f"{t.id}: lines {seen[t.id]} and {node.lineno}")
                seen.setdefault(t.id, node.lineno)
    assert not dup, "tolerances defined twice:\n" + "\n".join("  " + d for d in dup)


def test_the_existing_tolerance_names_stay_importable():
    from freecad_origami import tolerances as tol
    for name in ("EPS", "PLANARITY_REL", "DEGENERATE_AREA_REL", "MERGE_REL", "ANGLE_ABS",
                 "RESIDUAL_REL", "RANK_REL", "model_scale"):
        assert hasattr(tol, name), name
    assert (tol.PLANARITY_REL, tol.DEGENERATE_AREA_REL, tol.MERGE_REL, tol.ANGLE_ABS,
            tol.RESIDUAL_REL, tol.RANK_REL) == (1e-6, 1e-12, 1e-6, 1e-6, 1e-10, 1e-9)


def test_no_control_flow_on_error_text():
    """Callers test an error's type (FoldRangeError, NoPanelsError, …), never its message:
    a reworded message must not change what the program does (issue #15)."""
    import re
    pat = re.compile(r"""["'][^"']*["']\s+(not\s+)?in\s+str\(\s*\w+\s*\)""")
    found = []
    for path in sorted(PKG.rglob("*.py")):
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if pat.search(line):
                found.append(f"{path.relative_to(ROOT)}:{i}: {line.strip()}")
    assert not found, "control flow on an error's text:\n" + "\n".join(found)
