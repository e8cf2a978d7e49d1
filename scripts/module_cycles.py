#!/usr/bin/env python3
"""Import graph of the crate's modules, one node per source file; prints the cycles.

    python3 scripts/module_cycles.py          # exit 0: no cycle; 1: cycles printed
    python3 scripts/module_cycles.py --edges  # also print every edge

An edge A -> B means file A names an item of module B through a path (`use crate::b::X`,
`crate::b::f()`, `super::b::X`, `fontcomplete::b::X` in the binary), resolved to the longest
module path that is a file. Declaring a child (`mod b;`) is not an edge; re-exporting from it
(`pub use b::X`) is. Data is meant to flow one way (lib.rs): a cycle is a design fault.
"""
import re
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / "src"


def module_of(path: Path):
    rel = path.relative_to(SRC).with_suffix("")
    parts = list(rel.parts)
    if parts == ["lib"]:
        return ()
    if parts == ["main"]:
        return ("<bin>",)
    if parts[-1] == "mod":
        parts = parts[:-1]
    if parts[0] == "cli":  # binary-only modules (declared by main.rs)
        return ("<bin>",) + tuple(parts)
    return tuple(parts)


def strip_comments(text: str) -> str:
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    return re.sub(r'"(?:\\.|[^"\\])*"', '""', text)


def expand_use(tree: str):
    """`a::{b, c::{d, e}}` -> ['a::b', 'a::c::d', 'a::c::e']."""
    tree = tree.strip()
    m = re.match(r"^(.*?)\{(.*)\}$", tree, flags=re.S)
    if not m:
        return [re.sub(r"\s+as\s+\w+$", "", tree).strip()]
    prefix, inner = m.group(1), m.group(2)
    items, depth, cur = [], 0, ""
    for ch in inner:
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        if ch == "," and depth == 0:
            items.append(cur)
            cur = ""
        else:
            cur += ch
    items.append(cur)
    out = []
    for it in items:
        if it.strip():
            out.extend(expand_use(prefix + it.strip()))
    return out


def main():
    files = sorted(SRC.rglob("*.rs"))
    modules = {module_of(f): f for f in files}
    binary = {f for f in files if module_of(f)[:1] == ("<bin>",)}
    edges = set()
    for f in files:
        me = module_of(f)
        text = strip_comments(f.read_text())
        paths = []
        for m in re.finditer(r"\buse\s+([^;]+);", text):
            paths.extend(expand_use(m.group(1)))
        paths.extend(m.group(0) for m in re.finditer(r"\b(?:crate|super|fontcomplete)(?:::\w+)+", text))
        for p in paths:
            segs = [s for s in p.split("::") if s]
            # `use super::*` is a file's inline `mod tests` taking its parent: the same file.
            if not segs or segs == ["super", "*"]:
                continue
            if segs[0] == "crate" or (segs[0] == "fontcomplete" and f in binary):
                base, rest = (), segs[1:]
            elif segs[0] == "super":
                # In mod.rs and in a leaf file alike, `super` is the parent module.
                base, rest = me[:-1], segs[1:]
                while rest and rest[0] == "super":
                    base, rest = base[:-1], rest[1:]
            elif segs[0] == "self":
                base, rest = me, segs[1:]
            elif f in binary and segs[0] == "cli":
                base, rest = ("<bin>",), segs
            elif (me + (segs[0],)) in modules and me + (segs[0],) != me:
                # `use child::X` inside a module: a path relative to the module itself.
                base, rest = me, segs
            else:
                continue
            target = base
            for s in rest:
                if base + (s,) in modules or target + (s,) in modules:
                    target = target + (s,)
                else:
                    break
            # The crate root only re-exports (`crate::Error` is error.rs's): no edge to lib.rs.
            if target in modules and target != me and target != ():
                edges.add((me, target))
    name = lambda m: str(modules[m].relative_to(SRC.parent))
    if "--edges" in sys.argv:
        for a, b in sorted(edges):
            print(f"{name(a)} -> {name(b)}")
    # Cycles: strongly connected components with more than one node (Tarjan).
    graph = {m: [] for m in modules}
    for a, b in edges:
        graph[a].append(b)
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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
                comps.append(comp)

    sys.setrecursionlimit(10000)
    for v in graph:
        if v not in index:
            visit(v)
    print(f"{len(modules)} modules, {len(edges)} import edges, {len(comps)} cycles")
    for c in comps:
        members = set(c)
        print("cycle: " + ", ".join(sorted(name(m) for m in c)))
        for a, b in sorted(edges):
            if a in members and b in members:
                print(f"  {name(a)} -> {name(b)}")
    return 1 if comps else 0


if __name__ == "__main__":
    sys.exit(main())
