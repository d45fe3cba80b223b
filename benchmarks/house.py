"""The house's limits, measured: long functions and modules, import cycles, plate words
below the plants.

``python -m benchmarks.house [--json FILE]`` reports, for ``cosim/`` (and ``models/``
for the cycles):

- every function or method over 80 lines of code (its docstring, comments and blank
  lines not counted) and every module over 600 lines;
- every import cycle between modules (strongly connected parts of the import graph,
  imports inside functions counted), and the count of imports inside functions;
- every line of ``cosim/core``, ``cosim/fmi`` and ``cosim/ssp`` that names a plate or a
  ball (the project's own name ``ballplate-cosim`` aside);
- the pairs of places in ``cosim/``, ``models/`` and ``controllers/`` that share six or
  more consecutive lines of code (blank lines, comments and lines of brackets alone not
  counted; at most 15 such pairs).

Exit 0 when every limit holds, 1 otherwise (the report says which). It reads the code
with :mod:`ast`; nothing is imported.
"""

from __future__ import annotations

import argparse
import ast
import io
import json
import re
import sys
import tokenize
from pathlib import Path

__all__ = ["long_functions", "long_modules", "import_cycles", "plate_words", "repeated",
           "main"]

ROOT = Path(__file__).resolve().parents[1]
MAX_FUNCTION, MAX_MODULE = 80, 600
#: lines a repeated place shares at least, and the pairs of such places allowed
REPEAT_LINES, MAX_REPEATS = 6, 15
PLATE = re.compile(r"plate|ball", re.IGNORECASE)
OWN_NAME = re.compile(r"ballplate-cosim|ballplate_cosim")


def _modules(*packages: str):
    for pkg in packages:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            yield path


def _code_lines(source: str, node) -> int:
    """Lines of ``node`` that hold code: no docstring, comment-only or blank line."""
    lines = set()
    skip = set()
    body = getattr(node, "body", [])
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
            and isinstance(body[0].value.value, str):
        skip.update(range(body[0].lineno, body[0].end_lineno + 1))
    segment = "\n".join(source.splitlines()[node.lineno - 1:node.end_lineno])
    try:
        toks = list(tokenize.generate_tokens(io.StringIO(segment).readline))
    except (tokenize.TokenError, IndentationError):
        return node.end_lineno - node.lineno + 1
    for tok in toks:
        if tok.type in (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT,
                        tokenize.DEDENT, tokenize.ENDMARKER):
            continue
        for ln in range(tok.start[0], tok.end[0] + 1):
            lines.add(ln + node.lineno - 1)
    return len(lines - skip)


def long_functions(limit: int = MAX_FUNCTION) -> list[tuple[str, str, int]]:
    """(module path, qualified name, lines of code) of every function over ``limit``."""
    found = []
    for path in _modules("cosim"):
        source = path.read_text()
        tree = ast.parse(source)

        def visit(node, prefix):
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    name = prefix + child.name
                    n = _code_lines(source, child)
                    if n > limit:
                        found.append((str(path.relative_to(ROOT)), name, n))
                    visit(child, name + ".")
                elif isinstance(child, ast.ClassDef):
                    visit(child, prefix + child.name + ".")
        visit(tree, "")
    return sorted(found, key=lambda f: -f[2])


def long_modules(limit: int = MAX_MODULE) -> list[tuple[str, int]]:
    """(module path, lines) of every module of ``cosim/`` over ``limit`` lines."""
    found = [(str(p.relative_to(ROOT)), len(p.read_text().splitlines()))
             for p in _modules("cosim")]
    return sorted([f for f in found if f[1] > limit], key=lambda f: -f[1])


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path, name: str, known: set[str]):
    """(imported module, inside a function) of every import of ``path`` into ``known``."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    inside = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for sub in ast.walk(node):
                if isinstance(sub, (ast.Import, ast.ImportFrom)):
                    inside.add(id(sub))
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")
                up = up[:len(up) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            # ``from package import module`` depends on the package (its __init__ runs
            # first) and on the module
            targets = [base] + [f"{base}.{a.name}" for a in node.names
                                if f"{base}.{a.name}" in known]
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "import_module" \
                and node.args and isinstance(node.args[0], ast.Constant):
            targets = [node.args[0].value]
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                yield t, id(node) in inside or isinstance(node, ast.Call)


def import_cycles() -> tuple[list[list[str]], int]:
    """The import cycles of ``cosim/`` and ``models/`` (each a sorted list of modules,
    imports inside functions and through importlib counted) and the number of imports
    inside functions."""
    paths = {_module_name(p): p for p in _modules("cosim", "models")}
    known = set(paths)
    graph, inside = {}, 0
    for name, path in paths.items():
        deps = set()
        for t, late in _imports(path, name, known):
            deps.add(t)
            inside += late
        graph[name] = deps
    # Tarjan's strongly connected components
    index, low, stack, on, out = {}, {}, [], set(), []

    def strong(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while True:
                w = stack.pop()
                on.discard(w)
                part.append(w)
                if w == v:
                    break
            if len(part) > 1:
                out.append(sorted(part))
    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            strong(v)
    return sorted(out), inside


def plate_words() -> list[tuple[str, int, str]]:
    """(path, line number, line) of every line below the plants naming a plate or a
    ball."""
    found = []
    for pkg in ("cosim/core", "cosim/fmi", "cosim/ssp"):
        for path in _modules(pkg):
            for i, line in enumerate(path.read_text().splitlines(), 1):
                if PLATE.search(OWN_NAME.sub("", line)):
                    found.append((str(path.relative_to(ROOT)), i, line.strip()))
    return found


def _code(path: Path) -> list[tuple[int, str]]:
    """(line number, text without indentation) of the lines of code worth comparing."""
    out = []
    for i, line in enumerate(path.read_text().splitlines(), 1):
        text = line.strip()
        if not text or text.startswith("#") or not any(ch.isalnum() for ch in text):
            continue
        out.append((i, text))
    return out


def repeated(n: int = REPEAT_LINES) -> list[tuple[str, int, str, int, int]]:
    """The pairs of places sharing ``n`` or more consecutive lines of code:
    (path a, line a, path b, line b, lines shared), the longest first."""
    paths = [p for pkg in ("cosim", "models", "controllers") for p in _modules(pkg)]
    codes = {p: _code(p) for p in paths}
    seen: dict[tuple, list] = {}
    for p, code in codes.items():
        for j in range(len(code) - n + 1):
            seen.setdefault(tuple(t for _, t in code[j:j + n]), []).append((p, j))
    runs: dict[tuple, int] = {}  # (a, ja, b, jb) at a run's start -> windows in the run
    for places in seen.values():
        for x in range(len(places)):
            for y in range(x + 1, len(places)):
                (a, ja), (b, jb) = places[x], places[y]
                if a == b and abs(ja - jb) < n:
                    continue  # a window that overlaps itself
                runs[(a, ja, b, jb)] = 1
    out = []
    for (a, ja, b, jb) in sorted(runs):
        if (a, ja - 1, b, jb - 1) in runs:
            continue  # inside a longer run
        k = 1
        while (a, ja + k, b, jb + k) in runs:
            k += 1
        out.append((str(a.relative_to(ROOT)), codes[a][ja][0], str(b.relative_to(ROOT)),
                    codes[b][jb][0], k + n - 1))
    return sorted(out, key=lambda r: -r[4])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.house",
                                 description=__doc__.split("\n\n")[1])
    ap.add_argument("--json", type=Path, default=None, metavar="FILE",
                    help="also write the report as JSON")
    args = ap.parse_args(argv)
    functions, modules = long_functions(), long_modules()
    cycles, inside = import_cycles()
    plate = plate_words()
    print(f"functions over {MAX_FUNCTION} lines of code: {len(functions)}")
    for path, name, n in functions:
        print(f"  {path}:{name} {n}")
    print(f"modules over {MAX_MODULE} lines: {len(modules)}")
    for path, n in modules:
        print(f"  {path} {n}")
    print(f"import cycles: {len(cycles)} (imports inside functions: {inside})")
    for c in cycles:
        print("  " + " <-> ".join(c))
    print(f"lines naming a plate or a ball in cosim/core, cosim/fmi, cosim/ssp: {len(plate)}")
    for path, i, line in plate:
        print(f"  {path}:{i}: {line[:90]}")
    twice = repeated()
    print(f"pairs of places sharing {REPEAT_LINES}+ lines of code: {len(twice)} "
          f"(at most {MAX_REPEATS})")
    for a, la, b, lb, k in twice:
        print(f"  {a}:{la} = {b}:{lb} ({k} lines)")
    if args.json is not None:
        args.json.write_text(json.dumps({
            "long_functions": functions, "long_modules": modules, "import_cycles": cycles,
            "imports_inside_functions": inside, "plate_words": plate,
            "repeated": twice}, indent=1))
    return 0 if not (functions or modules or cycles or plate
                     or len(twice) > MAX_REPEATS) else 1


if __name__ == "__main__":
    sys.exit(main())
