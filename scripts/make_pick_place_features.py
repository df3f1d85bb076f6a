#!/usr/bin/env python3
"""Writes examples/data/pick-place-features.jsonl: a synthetic pick-and-place task whose steps
carry continuous `features` (what a perception encoder would give) instead of input symbols.

Five phases -- reach, grasp, lift, place, release -- each with its own prototype feature
vector (8-d) and mean action (dx, dy, dz, gripper); every step adds Gaussian noise to both.
About one episode in four fails its first grasp and goes back to reaching (the retry loop the
ENAP paper shows for StackLego). Seeded: the same seed writes the same bytes.

    python3 scripts/make_pick_place_features.py [--seed 7] [--episodes 40] [--out FILE]
"""

import argparse
import json
import random

PHASES = ["reach", "grasp", "lift", "place", "release"]
LENGTHS = {"reach": (4, 7), "grasp": (2, 3), "lift": (3, 5), "place": (3, 4), "release": (1, 2)}
ACTIONS = {
    "reach": [0.5, 0.0, -0.3, 1.0],
    "grasp": [0.0, 0.0, 0.0, -1.0],
    "lift": [0.0, 0.0, 0.5, -1.0],
    "place": [0.0, 0.5, -0.2, -1.0],
    "release": [0.0, 0.0, 0.0, 1.0],
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--out", default="examples/data/pick-place-features.jsonl")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    # Prototypes: 3 units apart along distinct axis pairs, so phases are well separated.
    protos = {}
    for i, p in enumerate(PHASES):
        v = [0.0] * 8
        v[i] = 3.0
        v[(i + 3) % 8] = 1.5
        protos[p] = v
    lines = []
    for e in range(args.episodes):
        plan = ["reach", "grasp"]
        if rng.random() < 0.25:
            plan += ["reach", "grasp"]
        plan += ["lift", "place", "release"]
        steps = []
        for phase in plan:
            lo, hi = LENGTHS[phase]
            for _ in range(rng.randint(lo, hi)):
                features = [round(x + rng.gauss(0.0, 0.25), 3) for x in protos[phase]]
                action = [round(a + rng.gauss(0.0, 0.05), 3) for a in ACTIONS[phase]]
                steps.append({"features": features, "action": action})
        lines.append(json.dumps({"id": f"ep{e:02d}", "steps": steps}, separators=(",", ":")))
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
