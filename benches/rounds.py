#!/usr/bin/env python3
"""Alternate criterion runs of one or two builds of the allocator bench, and
print medians over the rounds: each pair's ratio within a run (ours against
the plain-clarabel baseline, as `medians.py` does for one run) and, with
two builds, the second build's time over the first's in the same round.

On a machine whose speed drifts between runs (this project's shared
2-core machines: the same binary's baseline has varied by 30 % from one
run to the next), one run's ratios are noise; rounds of short runs in
alternation, with the median taken, are not.

    cargo bench --bench allocator --no-run          # prints the binary
    git worktree add /tmp/old REV && (cd /tmp/old && \\
        CARGO_TARGET_DIR=/tmp/old-target cargo bench --bench allocator --no-run)
    python3 benches/rounds.py --rounds 3 --filter 'three_contact|scaling' \\
        --groups three_contact,scaling \\
        /tmp/old-target/release/deps/allocator-HASH target/release/deps/allocator-HASH

Each build writes criterion's estimates under its own directory
(`target/rounds/<k>`), read back after every run.
"""
import argparse, collections, json, os, pathlib, shutil, statistics, subprocess

PAIRS = [("three_contact/screw", "three_contact/baseline")]
PAIRS += [(f"scaling/general/{n}", f"scaling/baseline/{n}") for n in (3, 4, 8, 16, 32, 64)]
PAIRS += [(f"reusable/reusable/{n}", f"reusable/baseline/{n}") for n in (3, 8, 32)]
PAIRS += [(f"reusable/reusable/{n}", f"reusable/fresh/{n}") for n in (3, 8, 32)]
PAIRS += [(f"infeasible/auto/{n}", f"infeasible/baseline/{n}") for n in (3, 8)]
PAIRS += [(f"large/{n}", f"large_clarabel/{n}") for n in (125, 250, 500, 1000)]
PAIRS += [(f"large_whole/{n}", f"large_clarabel/{n}") for n in (125, 250, 500, 1000)]


def medians(root):
    """Criterion's median estimate (µs) of every bench under `root`."""
    out = {}
    for est in pathlib.Path(root).glob("**/new/estimates.json"):
        # criterion writes `allocator/scaling/general/3` as
        # `allocator/scaling_general/3`; its benchmark.json keeps the id.
        meta = json.loads((est.parent / "benchmark.json").read_text())
        name = meta["full_id"].removeprefix("allocator/")
        out[name] = json.loads(est.read_text())["median"]["point_estimate"] / 1e3
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--filter", default="")
    ap.add_argument("--groups", default="",
                    help="ALLOCATOR_GROUPS for the bench: only these groups' setup runs")
    ap.add_argument("--measurement-time", default="2")
    ap.add_argument("binaries", nargs="+")
    a = ap.parse_args()
    times = collections.defaultdict(list)  # (build, bench) -> [per round]
    for r in range(a.rounds):
        for k, binary in enumerate(a.binaries):
            root = pathlib.Path("target/rounds") / str(k)
            shutil.rmtree(root / "criterion", ignore_errors=True)
            env = dict(os.environ, CARGO_TARGET_DIR=str(root.resolve()))
            if a.groups:
                env["ALLOCATOR_GROUPS"] = a.groups
            cmd = [binary, "--bench", a.filter, "--measurement-time",
                   a.measurement_time, "--warm-up-time", "0.5"]
            subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for name, t in medians(root / "criterion").items():
                times[(k, name)].append(t)
    builds = range(len(a.binaries))
    print(f"| pair | {' | '.join(f'build {k}: ours / other, ratio' for k in builds)} |")
    print(f"|---|{'---|' * len(a.binaries)}")
    for x, y in PAIRS:
        cells = []
        for k in builds:
            xs, ys = times.get((k, x)), times.get((k, y))
            if not (xs and ys):
                cells.append("")
                continue
            ratio = statistics.median(p / q for p, q in zip(xs, ys))
            cells.append(f"{statistics.median(xs):.1f} / {statistics.median(ys):.1f} µs, {ratio:.3f}")
        if any(cells):
            print(f"| {x} / {y} | {' | '.join(cells)} |")
    if len(a.binaries) == 2:
        print()
        print("| bench | build 1 / build 0 (median over rounds of the same round's ratio) |")
        print("|---|---|")
        for (k, name) in sorted(times):
            if k == 1 and (0, name) in times:
                rs = [p / q for p, q in zip(times[(1, name)], times[(0, name)])]
                print(f"| {name} | {statistics.median(rs):.3f} |")


if __name__ == "__main__":
    main()
