#!/usr/bin/env python3
"""Per-call cost of `enap.Controller.act` from Python (the PMM controller at every control step).

    pip install .
    python3 scripts/python_controller_bench.py [--calls 200000]

Replays the FrozenLake demonstrations' input symbols through the controller of
examples/models/frozenlake.json (symbol inputs) and through a PMM learned from three Gaussian
clusters of 16-d features (feature inputs, nearest-centroid symbolizer), and prints the mean
microseconds per `act` call, fastest of five rounds.
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np

import enap

ROOT = Path(__file__).resolve().parents[1]


def per_call(ctl, observations, calls):
    best = float("inf")
    for _ in range(5):
        ctl.reset()
        n = len(observations)
        t0 = time.perf_counter()
        for i in range(calls):
            if i % n == 0:
                ctl.reset()
            ctl.act(observations[i % n])
        best = min(best, (time.perf_counter() - t0) / calls)
    return best * 1e6


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200_000)
    args = ap.parse_args()

    pmm = enap.load(ROOT / "examples/models/frozenlake.json")
    episode = json.loads((ROOT / "examples/data/frozenlake.jsonl").read_text().splitlines()[0])
    symbols = [s["input"] for s in episode["steps"]]
    print(f"symbol inputs  (frozenlake.json, {pmm.size} states): {per_call(enap.Controller(pmm), symbols, args.calls):.2f} µs per act()")

    rng = np.random.default_rng(0)
    centres = rng.normal(scale=10.0, size=(3, 16))
    features = np.concatenate([c + rng.normal(scale=0.3, size=(100, 16)) for c in centres])
    order = np.concatenate([np.arange(i, 300, 100) for i in range(100)])
    actions = np.repeat(np.arange(3.0), 100)[order].reshape(-1, 1)
    model = enap.learn_pmm(actions, features=features[order], episode_starts=np.arange(0, 300, 3), min_cluster_size=10)
    rows = [features[order][t] for t in range(3)]
    print(f"feature inputs (16-d, {model.size} states, symbolizer): {per_call(enap.Controller(model), rows, args.calls):.2f} µs per act()")


if __name__ == "__main__":
    main()
