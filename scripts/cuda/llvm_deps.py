#!/usr/bin/env python3
"""Print LLVM's static component libraries in link order (each before what it needs), read from an
LLVM install's LLVMExports.cmake. Used by tracel-llvm-from-debian.sh to answer `llvm-config --libs`."""
import os
import re
import sys

exports, libdir = sys.argv[1], sys.argv[2]
text = open(exports).read()
deps = {}
for name, body in re.findall(r'set_target_properties\((LLVM\w+) PROPERTIES\n\s*INTERFACE_LINK_LIBRARIES "([^"]*)"', text):
    deps[name] = [d for d in body.split(";") if d.startswith("LLVM")]
for name in re.findall(r'add_library\((LLVM\w+) STATIC IMPORTED\)', text):
    deps.setdefault(name, [])
deps = {k: [d for d in v if d in deps] for k, v in deps.items() if os.path.exists(f"{libdir}/lib{k}.a")}
# Depth-first post-order on the reversed graph: a library is printed only after everything that
# needs it has been printed.
order, state = [], {}
def visit(n):
    if state.get(n) == 2:
        return
    if state.get(n) == 1:
        raise SystemExit(f"cycle at {n}")
    state[n] = 1
    for d in deps.get(n, []):
        visit(d)
    state[n] = 2
    order.append(n)
for n in sorted(deps):
    visit(n)
print(" ".join(f"-l{n}" for n in reversed(order)))
