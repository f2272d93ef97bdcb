#!/usr/bin/env python3
"""The module graph of geardyn's two crates, from the code's own paths: which top-level module
uses which, the import circles (strongly connected components) and the longest functions.

    tools/layers.py              # circles, per crate, and the 10 longest functions
    tools/layers.py --edges      # every module -> module use, with the file that makes it
    tools/layers.py --long 80    # every function over 80 lines
    tools/layers.py --check      # exit 1 on an import circle or a function over MAX_FN_LINES

A use is any `crate::<module>` path (in a `use`, a `use crate::{a, b}` group or inline in
code) and, in the geardyn crate, any `geardyn_core::<module>`; `super::` stays inside a module.
Comments and string literals are stripped first. Modules of geardyn-core re-exported by
geardyn (`crate::model` there) are reported as `core::model`.
"""

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# The longest a function of src may be (the guide's rule; no exceptions are needed today).
MAX_FN_LINES = 80
CRATES = {"geardyn": ROOT / "src", "core": ROOT / "src" / "core"}
CORE_MODULES = {p.stem if p.is_file() else p.name
                for p in (ROOT / "src" / "core").iterdir()
                if (p.suffix == ".rs" and p.stem != "lib") or (p.is_dir() and p.name != "target")}


def strip(text):
    """Code without comments, string and char literals (so doc examples and messages do not
    count as uses), newlines kept so line numbers stay true."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif c == "r" and re.match(r'r#*"', text[i:]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            hashes = re.match(r'r(#*)"', text[i:]).group(1)
            j = text.find('"' + hashes, i + 2 + len(hashes))
            j = n if j < 0 else j + 1 + len(hashes)
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j + 1
        elif c == "'" and re.match(r"'(\\.[^']*|[^'\\])'", text[i:]):
            i += re.match(r"'(\\.[^']*|[^'\\])'", text[i:]).end()
            out.append("' '")
        else:
            out.append(c)
            i += 1
    return "".join(out)


def module_of(path, crate_root):
    rel = path.relative_to(crate_root)
    first = rel.parts[0]
    return first[:-3] if first.endswith(".rs") else first


def files(crate):
    root = CRATES[crate]
    for p in sorted(root.rglob("*.rs")):
        if crate == "geardyn" and (root / "core") in p.parents:
            continue
        if p.name in ("lib.rs", "main.rs") and p.parent == root:
            continue
        yield p


def uses(text):
    """Top-level modules named after `crate::`, including `use crate::{a, b::c}` groups."""
    out = set(re.findall(r"\bcrate::([a-z_][a-z0-9_]*)", text))
    for group in re.findall(r"\bcrate::\{([^}]*)\}", text):
        out.update(re.findall(r"(?:^|[,{\s])([a-z_][a-z0-9_]*)", group))
    out.update(re.findall(r"\bgeardyn_core::([a-z_][a-z0-9_]*)", text))
    return out


def graph(crate):
    edges = {}
    for p in files(crate):
        src = module_of(p, CRATES[crate])
        text = strip(p.read_text())
        for dst in uses(text):
            if dst in ("self", "super", "crate") or dst == src:
                continue
            if crate == "geardyn" and dst in CORE_MODULES:
                dst = "core::" + dst
            edges.setdefault(src, {}).setdefault(dst, set()).add(str(p.relative_to(ROOT)))
    return edges


def circles(edges):
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    nodes = set(edges) | {d for e in edges.values() for d in e}

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(nodes):
        if v not in index:
            visit(v)
    return out


def functions(crate):
    """(lines, file:line, name) of every fn, by brace matching on stripped code."""
    out = []
    for p in files(crate) if crate != "geardyn" else list(files(crate)) + [CRATES[crate] / "main.rs", CRATES[crate] / "lib.rs"]:
        raw = p.read_text()
        code = strip(raw)
        # Keep line structure: strip() removes comments but not newlines.
        for m in re.finditer(r"\bfn\s+([a-zA-Z_][a-zA-Z0-9_]*)", code):
            i = code.find("{", m.end())
            semi = code.find(";", m.end())
            if i < 0 or (0 <= semi < i):
                continue
            depth, j = 0, i
            while j < len(code):
                if code[j] == "{":
                    depth += 1
                elif code[j] == "}":
                    depth -= 1
                    if depth == 0:
                        break
                j += 1
            start = code.count("\n", 0, m.start()) + 1
            end = code.count("\n", 0, j) + 1
            out.append((end - start + 1, f"{p.relative_to(ROOT)}:{start}", m.group(1)))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edges", action="store_true", help="list every module -> module use")
    ap.add_argument("--long", type=int, metavar="N", help="list every function over N lines")
    ap.add_argument("--check", action="store_true",
                    help=f"fail on an import circle or a function over {MAX_FN_LINES} lines")
    a = ap.parse_args()
    if a.check:
        return check()
    for crate in CRATES:
        edges = graph(crate)
        print(f"# {crate}: {len(set(edges) | {d for e in edges.values() for d in e})} modules")
        if a.edges:
            for src in sorted(edges):
                for dst in sorted(edges[src]):
                    print(f"  {src} -> {dst}   ({', '.join(sorted(edges[src][dst]))})")
        cs = circles(edges)
        print(f"  import circles: {len(cs)}")
        for c in cs:
            print("   ", " <-> ".join(c))
    fns = sorted(functions("core") + functions("geardyn"), reverse=True)
    if a.long is not None:
        over = [f for f in fns if f[0] > a.long]
        print(f"# functions over {a.long} lines: {len(over)}")
        for n, at, name in over:
            print(f"  {n:4} {at} {name}")
    else:
        print("# longest functions")
        for n, at, name in fns[:10]:
            print(f"  {n:4} {at} {name}")


def check():
    problems = [f"import circle in {crate}: {' <-> '.join(c)}"
                for crate in CRATES for c in circles(graph(crate))]
    problems += [f"{at} {name}: {n} lines (at most {MAX_FN_LINES})"
                 for n, at, name in functions("core") + functions("geardyn") if n > MAX_FN_LINES]
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
