#!/usr/bin/env python3
"""The functions longer than N body lines in the tracked C/C++ sources, tests/ skipped.

    fn_length.py [--max N] [ROOT]     (default: 80 lines; the tree this script is in)

A function body opens on a line that is exactly "{" and closes on the next line that is exactly
"}" (clang-format's Linux braces put a top-level body's braces alone at column 0; nothing else
does). Its length is the lines between them; its name is the first identifier before "(" in
the non-blank lines above the "{", comments left out. Prints "LINES FILE FUNCTION" per function
over N and exits 1 if there is any, 0 if none."""
import argparse
import os
import re
import subprocess
import sys

NAME = re.compile(r"([A-Za-z_][A-Za-z0-9_:~]*)\s*\(")
COMMENT = re.compile(r"/\*.*?\*/|//[^\n]*", re.S)


def long_functions(path, max_lines):
    """(lines, name) of each function in path longer than max_lines."""
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = f.read().split("\n")
    found = []
    start = None
    for i, line in enumerate(lines):
        if line == "{":
            start = i
        elif line == "}" and start is not None:
            body = i - start - 1
            if body > max_lines:
                found.append((body, header_name(lines, start)))
            start = None
    return found


def header_name(lines, brace):
    """The name in the header: the non-blank lines just above the opening brace, comments out."""
    j = brace - 1
    while j >= 0 and lines[j].strip():
        j -= 1
    names = NAME.findall(COMMENT.sub(" ", "\n".join(lines[j + 1:brace])))
    return names[0] if names else "?"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--max", type=int, default=80, metavar="N", help="longest body allowed (lines)")
    ap.add_argument("root", nargs="?", default=os.path.dirname(os.path.dirname(
        os.path.abspath(__file__))))
    args = ap.parse_args()
    files = subprocess.run(["git", "-C", args.root, "ls-files", "*.c", "*.cc", "*.h"],
                           check=True, capture_output=True, text=True).stdout.split()
    bad = 0
    for rel in sorted(files):
        if rel.startswith("tests/"):
            continue
        for body, name in long_functions(os.path.join(args.root, rel), args.max):
            print(f"{body} {rel} {name}")
            bad += 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
