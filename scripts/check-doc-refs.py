#!/usr/bin/env python3
"""Every `<name>.md` a source file cites must exist in the repo, and every `<name>.md §N` must name a
heading of that file.

A reference resolves against the citing file's folder and its parents, then docs/, then any tracked
file of that name. Sections: `als.md §3.3, §4.1` checks 3.3 and 4.1 in docs/als.md; a range
`§1.2–1.9` checks both ends. A heading counts when a `#` line starts with the number.
Exit 0 when all resolve; otherwise one line per broken reference (file:line: what) and exit 1.
"""
import os
import re
import subprocess
import sys

SCANNED = ("lib", "daemon", "tests", "scripts", "cmake", "bench", "emulation", "CMakeLists.txt")
SKIP_SUFFIXES = (".md", ".csv", ".json", ".txt", ".toml.expected")
REF = re.compile(r"((?:\.{1,2}/|[A-Za-z0-9_-]+/)*[A-Za-z0-9_.-]+\.md)\b((?:[\s,;]*(?:and\s+)?§\s?[0-9]+(?:\.[0-9]+)*(?:[–-][0-9]+(?:\.[0-9]+)*)?)*)")
SECTION = re.compile(r"§\s?([0-9]+(?:\.[0-9]+)*)(?:[–-]([0-9]+(?:\.[0-9]+)*))?")


def tracked_files(root):
    out = subprocess.run(["git", "-C", root, "ls-files", "--", *SCANNED, "docs", "config", "README.md"],
                         check=True, capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if line]


def headings(path, cache={}):
    if path not in cache:
        numbers = set()
        with open(path, encoding="utf-8") as f:
            for line in f:
                m = re.match(r"#+\s+([0-9]+(?:\.[0-9]+)*)(?:[\s.–-]|$)", line)
                if m:
                    numbers.add(m.group(1))
        cache[path] = numbers
    return cache[path]


def resolve(root, citing, name, by_basename):
    bases = []
    d = os.path.dirname(citing)
    while True:
        bases.append(d)
        if not d:
            break
        d = os.path.dirname(d)
    bases.append("docs")
    for base in bases:
        candidate = os.path.normpath(os.path.join(root, base, name))
        if os.path.isfile(candidate):
            return candidate
    matches = by_basename.get(os.path.basename(name), [])
    return os.path.join(root, matches[0]) if len(matches) == 1 else None


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")
    root = os.path.abspath(root)
    files = tracked_files(root)
    by_basename = {}
    for f in files:
        if f.endswith(".md"):
            by_basename.setdefault(os.path.basename(f), []).append(f)
    broken, refs, sections = [], 0, 0
    for rel in files:
        if rel.endswith(SKIP_SUFFIXES) or rel.startswith("tests/data/"):
            continue
        try:
            with open(os.path.join(root, rel), encoding="utf-8") as f:
                lines = f.readlines()
        except (UnicodeDecodeError, IsADirectoryError):
            continue
        for number, line in enumerate(lines, 1):
            for m in REF.finditer(line):
                name, cited = m.group(1), m.group(2)
                refs += 1
                target = resolve(root, rel, name, by_basename)
                if target is None:
                    broken.append(f"{rel}:{number}: {name} does not exist in the repo")
                    continue
                for s in SECTION.finditer(cited):
                    for sec in filter(None, s.groups()):
                        sections += 1
                        if sec not in headings(target):
                            broken.append(f"{rel}:{number}: {name} §{sec}: no such heading in "
                                          f"{os.path.relpath(target, root)}")
    for b in broken:
        print(b)
    print(f"{refs} references, {sections} section citations, {len(broken)} broken")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
