#!/usr/bin/env python3
"""Instructions per call of a bench's measured function, from callgrind (stdlib only).

  callgrind_ir.py BIN BENCH_ID TOGGLE [PART=REGEX ...]

Runs `valgrind --tool=callgrind --toggle-collect=TOGGLE BIN --bench --profile-time 2 BENCH_ID`
(criterion's profiling mode: the bench routine in a loop, no analysis), then reads
`callgrind_annotate --inclusive=yes --tree=caller`: the inclusive Ir of the toggled function
over its number of calls is the cost of one call. With PART arguments, also the inclusive Ir
per call of the functions whose names match each REGEX (summed over matching functions that
are not nested in one another is NOT attempted: give regexes of disjoint functions).
Prints one JSON object: {"id", "toggle", "calls", "ir_per_call", "parts": [[name, ir], ...]}.
"""
import json
import os
import re
import subprocess
import sys
import tempfile


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    binary, bench_id, toggle = sys.argv[1:4]
    parts = [a.split("=", 1) for a in sys.argv[4:]]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "cg.out")
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                        f"--toggle-collect={toggle}", binary, "--bench", "--profile-time", "2",
                        bench_id], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        tree = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--tree=caller", out],
                              capture_output=True, text=True, check=True).stdout
        flat = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", out],
                              capture_output=True, text=True, check=True).stdout
    pat = re.compile(toggle.replace("*", ".*"))
    # The toggled function's block: its callers from outside the toggle give calls.
    calls = 0
    incl = None
    block = []
    for line in tree.splitlines():
        if not line.strip():
            block = []
            continue
        block.append(line)
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+\*\s+(.*)", line)
        if m and pat.search(m.group(2)) and incl is None:
            incl = int(m.group(1).replace(",", ""))
            for c in block[:-1]:
                mm = re.match(r"\s*([\d,]+) \([^)]*\)\s+<\s+(.*?)\((\d[\d,]*)x\)", c)
                if mm and not pat.search(mm.group(2)):
                    calls += int(mm.group(3).replace(",", ""))
    if not incl or not calls:
        sys.exit(f"callgrind_ir: no calls of {toggle} found for {bench_id}")
    res = {"id": bench_id, "toggle": toggle, "calls": calls, "ir_per_call": incl / calls, "parts": []}
    funcs = []
    for line in flat.splitlines():
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+(\S.*)", line)
        if m:
            funcs.append((int(m.group(1).replace(",", "")), m.group(2)))
    for name, rx in parts:
        r = re.compile(rx)
        hits = [ir for ir, f in funcs if r.search(f)]
        # The largest inclusive cost among the matches (the outermost matching function).
        res["parts"].append([name, (max(hits) / calls) if hits else None])
    print(json.dumps(res))


if __name__ == "__main__":
    main()
