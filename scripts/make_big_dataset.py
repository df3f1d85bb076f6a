#!/usr/bin/env python3
"""Writes a large discrete trajectory dataset for `enap learn pmm` at scale, as JSON Lines and
as NumPy `.npz` with the same steps (keep them out of the repository: /tmp).

A pick-and-place-like task of five phases (reach, grasp, lift, place, release; one grasp in
four fails and goes back to reach). Each step shows an input symbol of its phase (`r0`/`r1` while
reaching, one symbol for each other phase) and takes a 2-d action around the phase's mean with
Gaussian noise (σ 0.05). Seeded: the same arguments write the same bytes.

    python3 scripts/make_big_dataset.py --steps 1000000 --out /tmp/big   # /tmp/big.jsonl, /tmp/big.npz

Needs NumPy only for the `.npz` file (`--no-npz` skips it).
"""

import argparse
import json
import random

PHASES = ["reach", "grasp", "lift", "place", "release"]
SYMBOLS = {"reach": ["r0", "r1"], "grasp": ["g"], "lift": ["l"], "place": ["p"], "release": ["o"]}
LENGTHS = {"reach": (3, 6), "grasp": (1, 3), "lift": (2, 4), "place": (2, 4), "release": (1, 2)}
MEANS = {"reach": (0.5, 0.0), "grasp": (0.0, -1.0), "lift": (0.0, 0.5), "place": (0.5, 0.5), "release": (0.0, 1.0)}


def episodes(steps, rng):
    total = 0
    while total < steps:
        plan = ["reach", "grasp"]
        if rng.random() < 0.25:
            plan += ["reach", "grasp"]
        plan += ["lift", "place", "release"]
        ep = []
        for phase in plan:
            lo, hi = LENGTHS[phase]
            for _ in range(rng.randint(lo, hi)):
                mx, my = MEANS[phase]
                ep.append(
                    (rng.choice(SYMBOLS[phase]), round(mx + rng.gauss(0, 0.05), 3), round(my + rng.gauss(0, 0.05), 3))
                )
        ep = ep[: steps - total]
        total += len(ep)
        yield ep


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="/tmp/big")
    ap.add_argument("--no-npz", action="store_true")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    names = sorted({s for v in SYMBOLS.values() for s in v})
    inputs, actions, starts = [], [], []
    with open(args.out + ".jsonl", "w") as f:
        for e, ep in enumerate(episodes(args.steps, rng)):
            starts.append(len(inputs))
            steps = [{"input": s, "action": [x, y]} for s, x, y in ep]
            f.write(json.dumps({"id": f"ep{e}", "steps": steps}, separators=(",", ":")) + "\n")
            inputs += [names.index(s) for s, _, _ in ep]
            actions += [(x, y) for _, x, y in ep]
    if not args.no_npz:
        import numpy as np

        np.savez(
            args.out + ".npz",
            actions=np.array(actions, dtype=np.float64),
            inputs=np.array(inputs, dtype=np.int64),
            input_names=np.array(names),
            episode_starts=np.array(starts, dtype=np.int64),
        )


if __name__ == "__main__":
    main()
