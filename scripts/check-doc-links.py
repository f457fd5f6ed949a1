#!/usr/bin/env python3
"""Checks that every relative link in README.md and docs/*.md resolves: the file exists and, for
a Markdown target, the #anchor is one of its headings (GitHub's anchors: lower case, punctuation
dropped, spaces to hyphens, -1, -2, ... for repeated headings). Exits 1, listing them, if not."""
import collections
import functools
import os
import re
import sys

os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
FILES = ["README.md"] + sorted("docs/" + f for f in os.listdir("docs") if f.endswith(".md"))


@functools.lru_cache(maxsize=None)
def anchors(path):
    seen, out, code = collections.Counter(), set(), False
    for line in open(path, encoding="utf-8"):
        if line.startswith("```"):
            code = not code
        m = None if code else re.match(r"^(#{1,6}) (.*)$", line)
        if m:
            text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", m.group(2)).strip().lower()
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
print(f"documentation links: {total} relative links, {len(bad)} broken")
for b in bad:
    print("  " + b)
sys.exit(1 if bad else 0)
