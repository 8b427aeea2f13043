#!/usr/bin/env python3
"""Throughput of the Python package, each comparison measured in one run:

- the vectorised `allocate_batch` against `screwgrasp batch` on the same
  grasps (20 000 at 4 and at 8 point contacts, two threads each; the batch
  command's time is its whole run, JSON in and out included);
- Ray Data on a local Ray of two workers against one, on the 20 000
  problems of 8 contacts (`screwgrasp.ray.solve_jsonl`, file in, file out).

Medians of `--repeat` runs (default 3). Run with the package installed:
`python benches/python_throughput.py`."""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import subprocess
import tempfile
import time

import numpy as np

import screwgrasp as sg

ROOT = pathlib.Path(__file__).resolve().parents[1]
CLI = ROOT / "target" / "release" / "screwgrasp"


def median_time(f, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def arrays(path: pathlib.Path):
    ps = [json.loads(line) for line in path.read_text().splitlines()]
    pos = np.array([[c["position"] for c in p["contacts"]] for p in ps])
    nor = np.array([[c["normal"] for c in p["contacts"]] for p in ps])
    mu = np.array([[c["friction"] for c in p["contacts"]] for p in ps])
    w = np.array([p["external_wrench"]["force"] + p["external_wrench"].get("torque", [0, 0, 0]) for p in ps])
    return pos, nor, mu, w


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--count", type=int, default=20000)
    args = ap.parse_args()
    if not CLI.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "screwgrasp"], cwd=ROOT, check=True)
    tmp = pathlib.Path(tempfile.mkdtemp())
    print("| measurement | median s | problems/s | ratio |")
    print("|---|---|---|---|")
    for k in (4, 8):
        f = tmp / f"g{k}.jsonl"
        subprocess.run([CLI, "generate", "--count", str(args.count), "--contacts", str(k), f], check=True)
        pos, nor, mu, w = arrays(f)
        t_cli = median_time(
            lambda: subprocess.run([CLI, "batch", f, "--jobs", "2", "--out", tmp / "o.jsonl"], check=True, capture_output=True),
            args.repeat,
        )
        t_vec = median_time(lambda: sg.allocate_batch(pos, nor, mu, w, threads=2), args.repeat)
        n = args.count
        print(f"| screwgrasp batch, {k} contacts, 2 threads | {t_cli:.3f} | {n / t_cli:.0f} | |")
        print(f"| allocate_batch, {k} contacts, 2 threads | {t_vec:.3f} | {n / t_vec:.0f} | {t_cli / t_vec:.2f} |")
    import ray

    import screwgrasp.ray as sgray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    f = tmp / "g8.jsonl"
    # A warm-up run starts the workers.
    sgray.solve_jsonl(f, tmp / "r.jsonl", concurrency=2)
    t1 = median_time(lambda: sgray.solve_jsonl(f, tmp / "r.jsonl", concurrency=1), args.repeat)
    t2 = median_time(lambda: sgray.solve_jsonl(f, tmp / "r.jsonl", concurrency=2), args.repeat)
    print(f"| Ray Data, {args.count} problems of 8 contacts, 1 worker | {t1:.3f} | {args.count / t1:.0f} | |")
    print(f"| Ray Data, {args.count} problems of 8 contacts, 2 workers | {t2:.3f} | {args.count / t2:.0f} | {t1 / t2:.2f} |")
    ray.shutdown()


if __name__ == "__main__":
    main()
