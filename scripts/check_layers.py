#!/usr/bin/env python3
"""The engine's rooms import only downward, and no two modules import each other in a circle (issue 19).

    python3 scripts/check_layers.py

Reads every src/**/*.rs of the library (not the CLI in src/main.rs and src/cli/, which sits above everything),
strips comments, string literals and `#[cfg(test)]` items (test code may reach upward to fixtures such as
`testdata`), and collects every `crate::a::b` path and every `super::` path. Each path is resolved to the
deepest module it names. Two checks, exit status 1 when either fails:

* rooms: the first segment of a module's path is its room; a room may import only rooms of a lower or equal
  rank in ROOMS below (the order data flows through the engine);
* circles: the module graph (file-level, inside rooms too) has no cycle;
* the lab apart: neither the wheel's bindings (src/python) nor any CLI verb but `eval` (src/cli/*.rs) names
  the lab (`eval`) or the test fixtures (`testdata`).
"""

import re
import sys
from pathlib import Path

# Rank of each room, lowest first: a room may import rooms of lower or equal rank. Rooms of equal rank may
# not import each other (that would be a circle in the room graph) - the check below reports it.
ROOMS = [
    ["error", "geom", "par"],
    ["take"],
    ["signal"],
    ["detect"],
    ["model"],
    # lock before pipeline: the pipeline wires the product's stages, the lock among them (issue 18 runs detect
    # and lock per stretch between track breaks there); the lock itself reads no pipeline type.
    ["lock"],
    ["pipeline"],
    ["output", "plot"],
    ["simulate"],
    ["train"],
    ["eval"],
    ["testdata"],
    ["python"],
]
RANK = {room: i for i, rooms in enumerate(ROOMS) for room in rooms}
# The lab and the fixtures: the product (every room ranked below them, the wheel's bindings, and every CLI
# verb but `eval`) must never import these, so detect, lock and the wheel build and run without them.
LAB = {"eval", "testdata"}
PRODUCT_ABOVE_LAB = {"python"}
LAB_VERBS = {"eval.rs"}

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src"


def module_of(path: Path) -> tuple:
    rel = path.relative_to(SRC).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "mod":
        parts = parts[:-1]
    if parts == ["lib"]:
        return ()
    return tuple(parts)


def strip(text: str) -> str:
    """Comments and string/char literals blanked (so a path in a doc or message is not an import)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i)
            i = n if j < 0 else j + 2
        elif (
            c == "r"
            and re.match(r'r#*"', text[i:])
            and not (i > 0 and (text[i - 1].isalnum() or text[i - 1] == "_"))
        ):
            m = re.match(r'r(#*)"', text[i:])
            end = '"' + m.group(1)
            j = text.find(end, i + len(m.group(0)))
            i = n if j < 0 else j + len(end)
            out.append('""')
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            i = j + 1
            out.append('""')
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:]):
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:])
            i += len(m.group(0))
            out.append("' '")
        else:
            out.append(c)
            i += 1
    return "".join(out)


def drop_cfg_test(text: str) -> str:
    """Remove every item carrying #[cfg(test)] (a module block, a function, a use line)."""
    while True:
        m = re.search(r"#\[cfg\(test\)\]", text)
        if not m:
            return text
        i = m.end()
        # The item ends at its matching closing brace, or at a ';' before any '{'.
        depth = 0
        j = i
        while j < len(text):
            if text[j] == "{":
                depth += 1
            elif text[j] == "}":
                depth -= 1
                if depth == 0:
                    j += 1
                    break
            elif text[j] == ";" and depth == 0:
                j += 1
                break
            j += 1
        text = text[: m.start()] + text[j:]


def main() -> int:
    # tests.rs files are `#[cfg(test)] mod tests;` (test code, like the inline test modules dropped below).
    files = [
        p
        for p in SRC.rglob("*.rs")
        if p.name not in ("main.rs", "tests.rs") and "cli" not in p.relative_to(SRC).parts
    ]
    modules = {module_of(p): p for p in files}
    edges = {}
    for mod, path in modules.items():
        text = drop_cfg_test(strip(path.read_text()))
        refs = set()
        # `use crate::{a::b, c}` groups: expand the first level.
        for m in re.finditer(r"\bcrate::\{([^}]*)\}", text):
            for part in m.group(1).split(","):
                part = part.strip()
                if part:
                    refs.add(tuple(re.split(r"::", part)))
        for m in re.finditer(r"\bcrate((?:::[A-Za-z_][A-Za-z0-9_]*)+)", text):
            refs.add(tuple(m.group(1).split("::")[1:]))
        # `super::x` from a module's own file: relative to the parent of a mod.rs's module, or of a file's.
        for m in re.finditer(r"\b((?:super::)+)([A-Za-z_][A-Za-z0-9_:]*)", text):
            ups = m.group(1).count("super::")
            base = list(mod)[:-ups] if ups <= len(mod) else []
            refs.add(tuple(base + m.group(2).split("::")))
        targets = set()
        for r in refs:
            # The deepest module the path names.
            for k in range(len(r), 0, -1):
                if tuple(r[:k]) in modules:
                    if tuple(r[:k]) != mod:
                        targets.add(tuple(r[:k]))
                    break
        edges[mod] = targets

    bad = []
    for mod, ts in sorted(edges.items()):
        if not mod:
            continue
        room = mod[0]
        if room not in RANK:
            bad.append(f"{'::'.join(mod)}: room '{room}' is not in ROOMS of scripts/check_layers.py")
            continue
        for t in sorted(ts):
            troom = t[0] if t else ""
            if not t or troom == room:
                continue
            if troom not in RANK:
                bad.append(f"{'::'.join(mod)} -> {'::'.join(t)}: room '{troom}' is not in ROOMS")
            elif RANK[troom] > RANK[room] or (RANK[troom] == RANK[room]):
                bad.append(
                    f"{'::'.join(mod)} -> {'::'.join(t)}: "
                    f"'{room}' may not import '{troom}' (upward or sideways)"
                )

    for mod, ts in sorted(edges.items()):
        if mod and mod[0] in PRODUCT_ABOVE_LAB:
            for t in sorted(ts):
                if t and t[0] in LAB:
                    bad.append(f"{'::'.join(mod)} -> {'::'.join(t)}: the product may not import the lab")
    for p in sorted((SRC / "cli").glob("*.rs")):
        if p.name in LAB_VERBS:
            continue
        text = drop_cfg_test(strip(p.read_text()))
        for room in sorted(LAB):
            if re.search(rf"\bfootplant::{room}\b", text):
                bad.append(f"src/cli/{p.name} -> {room}: a product verb may not import the lab")

    # Circles in the module graph (depth-first search, reporting one cycle per back edge).
    colour = {}
    stack = []

    def visit(m):
        colour[m] = 1
        stack.append(m)
        for t in sorted(edges.get(m, ())):
            if colour.get(t) == 1:
                cyc = stack[stack.index(t) :] + [t]
                bad.append("circle: " + " -> ".join("::".join(x) or "crate" for x in cyc))
            elif t not in colour:
                visit(t)
        stack.pop()
        colour[m] = 2

    for m in sorted(edges):
        if m not in colour:
            visit(m)

    n_edges = sum(len(t) for t in edges.values())
    if bad:
        print("\n".join(bad))
        print(f"check_layers: {len(bad)} problems ({len(edges)} modules, {n_edges} imports)")
        return 1
    print(f"check_layers: {len(edges)} modules, {n_edges} imports, rooms in order, no circle")
    return 0


if __name__ == "__main__":
    sys.exit(main())
