#!/usr/bin/env python3
"""Checks that every relative link in README.md and docs/*.md resolves: the file exists and, for
a Markdown target, the #anchor is one of its headings (GitHub's anchors: lower case, punctuation
dropped, spaces to hyphens, -1, -2, ... for repeated headings). Also checks that docs/README.md's
index lists, under each file, every ## and ### heading of that file, and names nothing that is
neither a heading nor a bold paragraph name there. Exits 1, listing the faults, if any."""
import collections
import functools
import os
import re
import sys

os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
FILES = ["README.md"] + sorted("docs/" + f for f in os.listdir("docs") if f.endswith(".md"))


@functools.lru_cache(maxsize=None)
def headings(path):
    """Every heading of `path` outside code blocks, as (level, text)."""
    code, out = False, []
    for line in open(path, encoding="utf-8"):
        if line.startswith("```"):
            code = not code
        m = None if code else re.match(r"^(#{1,6}) (.*)$", line)
        if m:
            out.append((len(m.group(1)), m.group(2).strip()))
    return tuple(out)


@functools.lru_cache(maxsize=None)
def anchors(path):
    seen, out = collections.Counter(), set()
    for _, h in headings(path):
        text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", h).strip().lower()
        a = re.sub(r"[^\w\- ]", "", text).replace(" ", "-")
        n = seen[a]
        seen[a] += 1
        out.add(a if n == 0 else f"{a}-{n}")
    return out


bad, total = [], 0
for f in FILES:
    for m in re.finditer(r"\]\(([^)\s]+)\)", open(f, encoding="utf-8").read()):
        target = m.group(1)
        if re.match(r"[a-z]+:", target):
            continue
        total += 1
        path, _, anchor = target.partition("#")
        dest = os.path.normpath(os.path.join(os.path.dirname(f), path)) if path else f
        if not os.path.exists(dest):
            bad.append(f"{f}: {target}: no such file")
        elif anchor and dest.endswith(".md") and anchor not in anchors(dest):
            bad.append(f"{f}: {target}: no such heading in {dest}")


index = open("docs/README.md", encoding="utf-8").read()
listed = 0
for m in re.finditer(r"^## \[[^\]]+\]\(([^)]+)\)\n(.*?)(?=^## |\Z)", index, re.S | re.M):
    f = "docs/" + m.group(1)
    sec = re.search(r"^Sections: (.*)$", m.group(2), re.M)
    if not sec:
        bad.append(f"docs/README.md: {f}: no Sections: line")
        continue
    names = [n.strip().rstrip(".").strip("*") for n in sec.group(1).split(" · ")]
    listed += len(names)
    text = open(f, encoding="utf-8").read()
    heads = [h for level, h in headings(f) if level in (2, 3)]
    for h in heads:
        if h not in names:
            bad.append(f"docs/README.md: {f}: heading not in the index: {h}")
    for n in names:
        if n not in heads and "**" + n not in text:
            bad.append(f"docs/README.md: {f}: indexed, but neither a heading nor bold there: {n}")
print(f"documentation links: {total} relative links, {listed} indexed sections, {len(bad)} faults")
for b in bad:
    print("  " + b)
sys.exit(1 if bad else 0)
