#!/usr/bin/env python3
"""Print the medians of the last `cargo bench` run (criterion's estimates)
and the ratios the issues set targets for, as a Markdown table."""
import json, pathlib, sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
med = {}
for est in root.glob("**/new/estimates.json"):
    bench = est.parent.parent.relative_to(root).as_posix()
    med[bench] = json.loads(est.read_text())["median"]["point_estimate"] / 1e3  # µs

def row(name):
    return med.get(name)

print("| benchmark | median (µs) |")
print("|---|---|")
for k in sorted(med):
    print(f"| {k} | {med[k]:.3f} |")

print()
print("| comparison | ratio |")
print("|---|---|")
for n in [3, 4, 8, 16, 32, 64]:
    g, b = row(f"allocator/scaling_general/{n}"), row(f"allocator/scaling_baseline/{n}")
    if g and b:
        print(f"| general / baseline, N = {n} | {g / b:.2f} |")
s, g, b = row("allocator/three_contact_screw"), row("allocator/three_contact_general"), row("allocator/three_contact_baseline")
if s and b:
    print(f"| screw / baseline, N = 3 | {s / b:.2f} |")
if s and g:
    print(f"| screw / general, N = 3 | {s / g:.2f} |")
for n in [3, 8, 32]:
    r, f = row(f"allocator/reusable_reusable/{n}"), row(f"allocator/reusable_fresh/{n}")
    if r and f:
        print(f"| reusable / fresh, N = {n} | {r / f:.2f} |")
