#!/usr/bin/env python3
"""check_layers: haze's layer check. Every #include "name.h" under src/ and tools/ must name a
header of its own layer or a lower one (src/README.md has the map); a header name must be
unknown nowhere and live in one folder only, since includes are bare (one include directory
per folder). Standard library only; run by CTest (layer_check) and CI.

usage: check_layers.py [ROOT]   (ROOT: the repository, default the parent of this file's folder)
Exit 0 when the tree keeps the layers, 1 with one line per violation otherwise."""
import os
import re
import sys

# Lowest first; a file may include its own layer or any lower one.
LAYERS = ["base", "fields", "accel", "scene", "render", "api"]
TOOLS_LAYER = len(LAYERS)          # tools/ (the CLI) sits above the library
INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]+"([^"]+)"', re.M)
SOURCE_EXT = (".c", ".h", ".cpp")
COMMENT = re.compile(r"/\*.*?\*/|//[^\n]*", re.S)


def strip_comments(text):
    """text with its comments blanked, newlines kept (line numbers stay right)."""
    return COMMENT.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)


def layer_of(rel):
    """Layer index of a source file by its folder, or None for a file outside the map."""
    parts = rel.split("/")
    if parts[0] == "tools":
        return TOOLS_LAYER
    if parts[0] == "src" and len(parts) >= 3 and parts[1] in LAYERS:
        return LAYERS.index(parts[1])
    return None


def main(argv):
    root = os.path.abspath(argv[1] if len(argv) > 1 else
                           os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    problems = []
    files = []
    for top in ("src", "tools"):
        for d, _, names in os.walk(os.path.join(root, top)):
            for n in sorted(names):
                if n.endswith(SOURCE_EXT):
                    files.append(os.path.relpath(os.path.join(d, n), root).replace(os.sep, "/"))
    headers = {}
    for rel in files:
        if layer_of(rel) is None:
            problems.append(f"{rel}: outside the layer folders (src/{{{','.join(LAYERS)}}}/, tools/)")
        if rel.endswith(".h"):  # src/ and tools/ (the CLI's own header, above every layer)
            headers.setdefault(os.path.basename(rel), []).append(rel)
    for name, where in sorted(headers.items()):
        if len(where) > 1:
            problems.append(f"{where[1]}: header name {name} also in {where[0]} (includes are bare)")
    for rel in sorted(files):
        mine = layer_of(rel)
        if mine is None:
            continue
        with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
            text = strip_comments(f.read())
        for m in INCLUDE.finditer(text):
            inc = m.group(1)
            line = text.count("\n", 0, m.start()) + 1
            if inc.startswith("haze/"):
                if not os.path.exists(os.path.join(root, "include", inc)):
                    problems.append(f"{rel}:{line}: {inc} is not a public header in include/")
                continue
            if "/" in inc:
                problems.append(f"{rel}:{line}: include \"{inc}\" is not bare (one include folder per layer)")
                continue
            where = headers.get(inc)
            if not where:
                problems.append(f"{rel}:{line}: include \"{inc}\" names no header under src/ or tools/")
                continue
            theirs = layer_of(where[0])
            if theirs > mine:
                lname = LAYERS[mine] if mine < len(LAYERS) else "tools"
                problems.append(f"{rel}:{line}: includes {where[0]} ({LAYERS[theirs]}, "
                                f"layer {theirs}) from {lname} (layer {mine}): layers only point down")
    for p in problems:
        print(p)
    if problems:
        print(f"check_layers: {len(problems)} problem(s) in {root}")
        return 1
    print(f"check_layers: {len(files)} files keep the layers {' -> '.join(LAYERS)} -> tools")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
