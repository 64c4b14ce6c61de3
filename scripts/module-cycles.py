#!/usr/bin/env python3
"""The module graph of every crate, from its `use crate::...` / `super::` paths: prints the import
circles (strongly connected groups of more than one module) and, per crate, the back arrows (a
module importing one of its ancestors: `crate::a` used from `crate::a::b`). Exit 1 when a crate
has a circle, or the server a back arrow (issue 27's rule; CI runs this).

A module is a file (`foo.rs`, `foo/mod.rs`); `use crate::a::b::C` is an arrow to the deepest module
of the path that exists. Test modules (`#[cfg(test)] mod tests` and files under tests/, benches/)
are left out: tests may reach anywhere.

Usage: scripts/module-cycles.py [--verbose]
"""
import os, re, sys

ROOTS = {"neurosym-proto": "proto/src"}
for d in sorted(os.listdir("src")):
    if os.path.isdir(f"src/{d}/src"):
        ROOTS[f"neurosym-{d}"] = f"src/{d}/src"


def modules(src):
    """module path (tuple) -> file"""
    out = {}
    for dirpath, _, files in os.walk(src):
        for f in files:
            if not f.endswith(".rs"):
                continue
            rel = os.path.relpath(os.path.join(dirpath, f), src)
            parts = rel[:-3].split(os.sep)
            if parts[-1] == "mod" or (len(parts) == 1 and parts[0] in ("lib", "main")):
                parts = parts[:-1]
            if parts and parts[0] in ("bin",):
                continue
            out[tuple(parts)] = os.path.join(dirpath, f)
    return out


def strip_tests(text):
    """The file without its `#[cfg(test)]` items (a test module or function to its closing brace)."""
    out, i = [], 0
    for m in re.finditer(r"#\[cfg\((all\()?test[^\]]*\]\s*(pub(\([^)]*\))?\s+)?(mod|fn)\s", text):
        if m.start() < i:
            continue
        out.append(text[i:m.start()])
        j = text.find("{", m.end())
        depth, k = 0, j
        while k < len(text):
            depth += {"{": 1, "}": -1}.get(text[k], 0)
            k += 1
            if depth == 0:
                break
        i = k
    out.append(text[i:])
    return "".join(out)


def code_only(text):
    """The text without comments and string literals (crudely: enough for paths)."""
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r'r#*"(?:.|\n)*?"#*', '""', text)
    return re.sub(r'"(?:\\.|[^"\\])*"', '""', text)


def use_paths(text):
    """Every `crate::`/`super::`/`self::` path of the file's `use` items (braces expanded)."""
    text = code_only(text)
    paths = []
    for m in re.finditer(r"\buse\s+([^;]+);", text):
        paths += expand(m.group(1).replace("\n", " ").replace(" ", ""))
    paths += re.findall(r"\b((?:crate|super)(?:::\w+)+)", text)
    return paths


def expand(tree):
    depth, cut = 0, None
    for i, c in enumerate(tree):
        if c == "{":
            if depth == 0:
                cut = i
            depth += 1
        elif c == "}":
            depth -= 1
    if cut is None or "}" not in tree:
        return [tree]
    prefix, inner = tree[:cut], tree[cut + 1:tree.rindex("}")]
    parts, depth, start = [], 0, 0
    for i, c in enumerate(inner):
        depth += {"{": 1, "}": -1}.get(c, 0)
        if c == "," and depth == 0:
            parts.append(inner[start:i]); start = i + 1
    parts.append(inner[start:])
    return [q for p in parts if p for q in expand(prefix + p)]


def resolve(path, here, mods, is_mod_file):
    segs = path.split("::")
    if segs[0] == "crate":
        base, segs = (), segs[1:]
    elif segs[0] in ("super", "self"):
        base = here if is_mod_file else here[:-1]
        while segs and segs[0] in ("super", "self"):
            if segs[0] == "super":
                base = base[:-1]
            segs = segs[1:]
    else:
        return None
    target = base
    for s in segs:
        if base + (s,) in mods or target + (s,) in mods:
            target = target + (s,)
        else:
            break
    return target if target in mods else None


def sccs(graph):
    index, low, stack, on, out, n = {}, {}, [], set(), [], [0]
    def visit(v):
        index[v] = low[v] = n[0]; n[0] += 1; stack.append(v); on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w); low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop(); on.discard(w); comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(comp)
    sys.setrecursionlimit(10000)
    for v in graph:
        if v not in index:
            visit(v)
    return out


def name(m):
    return "::".join(m) or "crate"


failed = False
verbose = "--verbose" in sys.argv
for crate, src in ROOTS.items():
    mods = modules(src)
    graph, back = {}, []
    for mod, path in mods.items():
        text = strip_tests(open(path).read())
        is_mod_file = path.endswith(("mod.rs", "lib.rs", "main.rs"))
        for p in use_paths(text):
            t = resolve(p, mod, mods, is_mod_file)
            if t is None or t == mod or t == ():
                continue
            graph.setdefault(mod, set()).add(t)
            if mod[:len(t)] == t:
                back.append((mod, t))
    # An arrow from a module to its own child is how a parent uses its rooms: not a circle by
    # itself; a circle needs a child that imports its parent too (a back arrow).
    circles = sccs(graph)
    arrows = sum(len(v) for v in graph.values())
    print(f"{crate}: {len(mods)} modules, {arrows} arrows, {len(back)} back arrows, {len(circles)} circles")
    for c in circles:
        print("  circle: " + " <-> ".join(sorted(name(m) for m in c)))
    for m, t in back if verbose or crate == "neurosym-server" else []:
        print(f"  back arrow: {name(m)} -> {name(t)}")
    if circles or (crate == "neurosym-server" and back):
        failed = True
sys.exit(1 if failed else 0)
