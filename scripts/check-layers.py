#!/usr/bin/env python3
"""The layer rule: a folder of src/ is a layer, and includes never point upward.

    python3 scripts/check-layers.py

The order is the one line of README.md's layout block that starts with
"Layers:" (lowest first; "<" between layers, "," between folders of one
layer), so the README and this check cannot disagree. A file in src/F may
include its own folder's headers, those of folders in lower layers, and the
public headers (tubedem/...); not those of a folder beside F in its layer,
nor above it. Every folder of src/ must be placed in the order. Public
headers include only public headers; examples only <tubedem/...> and the
system's. Exits 1 with one line per offending include (file:line), 0 when
the tree is clean.
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def layer_order():
    path = os.path.join(ROOT, "README.md")
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"^\s*Layers:\s*(.+?)\s*$", line)
            if m:
                rank = {}
                for i, group in enumerate(m.group(1).split("<")):
                    for folder in group.split(","):
                        folder = folder.strip()
                        if folder:
                            rank[folder] = i
                return rank
    sys.exit("check-layers: README.md has no line 'Layers: a < b, c < ...' in its layout block")


def includes(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        for n, line in enumerate(f, 1):
            m = INCLUDE.match(line)
            if m:
                yield n, m.group(1), m.group(2)


def sources(top, exts):
    for d, _, files in os.walk(os.path.join(ROOT, top)):
        for name in sorted(files):
            if name.endswith(exts):
                yield os.path.join(d, name)


def main():
    rank = layer_order()
    src = os.path.join(ROOT, "src")
    folders = sorted(e for e in os.listdir(src) if os.path.isdir(os.path.join(src, e)))
    bad = []
    for folder in folders:
        if folder not in rank:
            bad.append(f"src/{folder}/: not in README.md's 'Layers:' line (place it in the order)")
    for path in sources("src", (".c", ".h", ".inl", ".in")):
        rel = os.path.relpath(path, ROOT)
        own = rel.split(os.sep)[1]
        for n, kind, target in includes(path):
            if kind == "<" or "/" not in target:
                continue  # the system's, or a header of the file's own folder
            top = target.split("/")[0]
            if top == "tubedem" or top == own:
                continue
            where = f"{rel}:{n}: #include \"{target}\""
            if top not in rank:
                bad.append(f"{where}: {top}/ is not a layer of src/")
            elif own in rank and rank[top] > rank[own]:
                bad.append(f"{where}: {own}/ may not include {top}/, a higher layer")
            elif own in rank and rank[top] == rank[own]:
                bad.append(f"{where}: {own}/ may not include {top}/, beside it in its layer")
    for path in sources("include", (".h",)):
        rel = os.path.relpath(path, ROOT)
        for n, kind, target in includes(path):
            if kind == '"' and not target.startswith("tubedem/"):
                bad.append(f"{rel}:{n}: #include \"{target}\": a public header includes only tubedem/ headers")
    for path in sources("examples", (".c", ".h")):
        rel = os.path.relpath(path, ROOT)
        for n, kind, target in includes(path):
            if kind == '"' or (target.split("/")[0] in rank and "/" in target):
                bad.append(f"{rel}:{n}: #include {target}: examples use the installed <tubedem/...> only")
    for line in bad:
        print(f"check-layers: {line}", file=sys.stderr)
    if bad:
        return 1
    print(f"check-layers: OK ({len(folders)} folders of src/ in {max(rank.values()) + 1} layers)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
