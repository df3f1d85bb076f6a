#!/usr/bin/env python3
"""Your demonstrations as an enap dataset: JSON Lines (standard library) or NumPy .npz.

Robot-learning code usually keeps demonstrations as flat per-step arrays plus episode
boundaries: observations [N, k], actions [N, d], and the index where each episode starts.
enap reads exactly that, in either of two files:

- JSON Lines: one episode per line, {"id": ..., "steps": [{"features": [...], "action": [...]}]}
  (or "input": a symbol you already have, instead of "features");
- .npz: arrays `features` [N, k] (or `inputs` [N] with `input_names`), `actions` [N, d] and
  `episode_starts` [E], as numpy.savez writes them.

Usage: python3 examples/robot_logs.py OUT.jsonl [OUT.npz]
(the .npz needs NumPy; the book's tutorial "Your robot logs" runs the JSON Lines half).
"""

import json
import math
import random
import sys


def demonstrations(episodes=12, seed=3):
    """A stand-in for your logs: a gripper that reaches, closes, and lifts; in some episodes
    the first grasp slips and it reaches again. Observations are 3 noisy sensor readings
    (distance to the object, finger gap, height); actions are 2-d velocity commands."""
    rng = random.Random(seed)
    # phase: (distance, gap, height), action
    phases = {
        "reach": ((1.0, 1.0, 0.0), (0.5, 0.0)),
        "grasp": ((0.0, 1.0, 0.0), (0.0, -0.5)),
        "lift": ((0.0, 0.2, 1.0), (0.0, 0.0)),
    }
    obs, actions, starts = [], [], []
    for e in range(episodes):
        starts.append(len(obs))
        plan = ["reach", "grasp"] + (["reach", "grasp"] if e % 3 == 0 else []) + ["lift"]
        for phase in plan:
            centre, action = phases[phase]
            for _ in range(rng.randint(3, 5)):
                obs.append([round(c + rng.gauss(0, 0.05), 3) for c in centre])
                actions.append([round(a + rng.gauss(0, 0.02), 3) for a in action])
    return obs, actions, starts


def write_jsonl(path, obs, actions, starts):
    """One episode per line; `features` become enap's input symbols (enap symbolize)."""
    ends = starts[1:] + [len(obs)]
    with open(path, "w") as f:
        for e, (a, b) in enumerate(zip(starts, ends)):
            steps = [{"features": obs[i], "action": actions[i]} for i in range(a, b)]
            f.write(json.dumps({"id": f"demo{e:02}", "steps": steps}) + "\n")


def write_npz(path, obs, actions, starts):
    import numpy as np

    np.savez(path, features=np.array(obs), actions=np.array(actions),
             episode_starts=np.array(starts, dtype=np.int64))


if __name__ == "__main__":
    obs, actions, starts = demonstrations()
    assert all(math.isfinite(x) for row in obs + actions for x in row)
    write_jsonl(sys.argv[1], obs, actions, starts)
    print(f"wrote {len(starts)} episodes, {len(obs)} steps to {sys.argv[1]}")
    if len(sys.argv) > 2:
        write_npz(sys.argv[2], obs, actions, starts)
        print(f"wrote {sys.argv[2]}")
