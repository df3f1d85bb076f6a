#!/usr/bin/env python3
"""`enap symbolize` against Python's `hdbscan` on the same data, in one run: times and ARI.

The data: episodes that walk through four phases (the shape of the issue's robot logs), each
phase a Gaussian blob around its own prototype in 64 dimensions; seeded, written as an enap
`.npz` dataset (`features`, zero `actions`, `episode_starts`). Both sides do the same thing:
z-score every dimension, project onto 10 principal components, HDBSCAN with
min_cluster_size = max(10, round(0.035 N)), min_samples = max(2, round(0.25 mcs)) and cluster
selection ε = 0.05 (Python: `algorithm="boruvka_kdtree"`). Times are wall clock: enap's is the
whole `enap symbolize` process (reading the file, writing the symbolized dataset); Python's is
scaling + PCA + HDBSCAN on arrays already in memory. Noise counts as one more label in the ARI.

    python3 -m venv /tmp/hdbvenv && /tmp/hdbvenv/bin/pip install hdbscan scikit-learn numpy
    cargo build --release
    /tmp/hdbvenv/bin/python scripts/hdbscan_compare.py --steps 100000 [--enap target/release/enap] [--threads 0,1]
    /tmp/hdbvenv/bin/python scripts/hdbscan_compare.py --steps 1000000 --sample 100000 --no-python

`--threads 0,1` runs enap once with every core (rayon's default) and once with
RAYON_NUM_THREADS=1; Python's hdbscan keeps its own default (core distances on up to 4 jobs).
`--sample M` passes `--sample M` to enap (fit on M seeded rows, the rest assigned); with
`--against-full` it also runs enap without sampling and reports the ARI between the two.
Data files go to a temporary directory that is removed afterwards.
"""

import argparse
import json
import os
import subprocess
import tempfile
import time

import numpy as np

PHASES = 4
DIM = 64


def make_data(steps, seed):
    rng = np.random.default_rng(seed)
    protos = rng.normal(0.0, 1.0, size=(PHASES, DIM)) * 1.5
    labels = np.empty(steps, dtype=np.int64)
    starts = []
    t = 0
    while t < steps:
        starts.append(t)
        for p in range(PHASES):
            n = int(rng.integers(5, 16))
            labels[t : t + n] = p
            t += n
            if t >= steps:
                break
    labels = labels[:steps]
    features = protos[labels] + rng.normal(0.0, 1.0, size=(steps, DIM))
    return features, labels, np.array(starts, dtype=np.int64)


def sizes(n):
    mcs = max(10, int(round(0.035 * n)))
    ms = max(2, int(round(0.25 * mcs)))
    return mcs, ms


def run_enap(enap, path, out, sample, threads=0):
    cmd = [enap, "symbolize", "--data", path, "--out", out, "--json"]
    if sample:
        cmd += ["--sample", str(sample)]
    env = dict(os.environ)
    if threads:
        env["RAYON_NUM_THREADS"] = str(threads)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"enap failed: {res.stderr}")
    names = []
    with open(out) as f:
        for line in f:
            names += [s["input"] for s in json.loads(line)["steps"]]
    return wall, np.array(names), json.loads(res.stdout)


def main():
    from sklearn.metrics import adjusted_rand_score

    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=100000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--enap", default="target/release/enap")
    ap.add_argument("--sample", type=int, default=0)
    ap.add_argument("--against-full", action="store_true")
    ap.add_argument("--no-python", action="store_true")
    ap.add_argument(
        "--threads",
        default="0",
        help="comma-separated enap thread counts, one run each (0: every core, the default)",
    )
    args = ap.parse_args()
    thread_counts = [int(t) for t in args.threads.split(",")]

    features, truth, starts = make_data(args.steps, args.seed)
    mcs, ms = sizes(args.steps)
    print(f"{args.steps} steps x {DIM}-d, {PHASES} phases; min_cluster_size {mcs}, min_samples {ms}, epsilon 0.05")
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "data.npz")
        np.savez(path, features=features, actions=np.zeros((args.steps, 2)), episode_starts=starts)
        out = os.path.join(tmp, "out.jsonl")
        runs = []
        for threads in thread_counts:
            wall, names, summary = run_enap(args.enap, path, out, args.sample, threads)
            runs.append((threads, wall, names))
            clusters = summary["symbolizer"]["clusters"] if "symbolizer" in summary else summary["clusters"]
            print(
                f"enap symbolize{' --sample ' + str(args.sample) if args.sample else ''}"
                f" ({threads or 'all'} thread{'s' if threads != 1 else ''}): {wall:.2f} s, "
                f"{clusters} clusters, ARI vs phases {adjusted_rand_score(truth, names):.4f}"
            )
        if args.sample and args.against_full:
            full_wall, full_names, _ = run_enap(args.enap, path, out, 0)
            print(
                f"enap symbolize (full fit): {full_wall:.2f} s; "
                f"ARI sample vs full {adjusted_rand_score(full_names, runs[0][2]):.4f}"
            )
    if args.no_python:
        return
    import hdbscan
    from sklearn.decomposition import PCA
    from sklearn.preprocessing import StandardScaler

    t0 = time.perf_counter()
    z = StandardScaler().fit_transform(features)
    p = PCA(n_components=10, svd_solver="full").fit_transform(z)
    py = hdbscan.HDBSCAN(
        min_cluster_size=mcs, min_samples=ms, cluster_selection_epsilon=0.05, algorithm="boruvka_kdtree"
    ).fit_predict(p)
    py_wall = time.perf_counter() - t0
    clusters = len(set(py) - {-1})
    print(f"python hdbscan {hdbscan.__version__ if hasattr(hdbscan, '__version__') else ''}: {py_wall:.2f} s, {clusters} clusters, {(py == -1).sum()} noise")
    for threads, wall, names in runs:
        print(
            f"ARI enap ({threads or 'all'} threads) vs python: {adjusted_rand_score(py, names):.4f}; "
            f"python / enap time: {py_wall / wall:.1f}x"
        )


if __name__ == "__main__":
    main()
