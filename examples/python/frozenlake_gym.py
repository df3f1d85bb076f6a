"""A PMM learned from demonstrations drives Gymnasium's FrozenLake, and is checked.

1. A scripted expert (the optimal policy of the slippery 4x4 lake, by value iteration on the
   environment's own transition table) plays 300 seeded episodes.
2. `enap.learn_pmm` learns a probabilistic Mealy machine from them (inputs: the cell observed;
   actions: the expert's move, one-hot), once from every episode and once from the successful
   ones only.
3. The PMM learned from successes acts in the environment in closed loop (`enap.Controller`:
   the move is the arg-max of its action prior a_base), and its success rate is compared with the
   expert's, with 95% Wilson intervals.
4. A safety property is checked on both PMMs: "the agent is never on a hole". It is violated on
   the PMM of all episodes -- the counterexample names the demonstration that fell in -- and
   holds on the PMM of the successful ones.

Needs `pip install gymnasium`. Run: `python examples/python/frozenlake_gym.py`.
"""

import math
import sys

import gymnasium as gym
import numpy as np

import enap

HOLES = [5, 7, 11, 12]
# The goal (c15) is next to c11, a hole, and c14: every run to the goal passes c14 first.
GOAL_AFTER_C14 = "!(!(in = c14) U in = c15)"


def never_in_a_hole(model):
    """LTLf "never on a hole", over the holes the model has as inputs (a formula may only name
    inputs the model has); `None` when it has none."""
    holes = [f"c{h}" for h in HOLES if f"c{h}" in model.inputs]
    return "G !(" + " | ".join(f"in = {h}" for h in holes) + ")" if holes else None


def optimal_policy(env, gamma=0.99, sweeps=1000):
    """Value iteration on FrozenLake's transition table P[s][a] = [(p, s', r, done), ...]."""
    P = env.unwrapped.P
    n = len(P)
    value = np.zeros(n)
    for _ in range(sweeps):
        q = np.array([[sum(p * (r + gamma * value[t] * (not d)) for p, t, r, d in P[s][a]) for a in range(4)] for s in range(n)])
        value = q.max(axis=1)
    return q.argmax(axis=1)


def wilson(successes, n, z=1.96):
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def record(env, policy, episodes, seed):
    """Expert episodes as lists of (cell, move); the last step is the cell the episode ended in,
    with no move (as in the ENAP paper's FrozenLake data)."""
    demos = []
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        steps, done, reward = [], False, 0.0
        while not done:
            move = int(policy[obs])
            steps.append((obs, move))
            obs, reward, terminated, truncated, _ = env.step(move)
            done = terminated or truncated
        steps.append((obs, None))
        demos.append((steps, reward > 0))
    return demos


def arrays(demos):
    cells, actions, starts = [], [], []
    for steps, _ in demos:
        starts.append(len(cells))
        for cell, move in steps:
            cells.append(f"c{cell}")
            actions.append(np.eye(4)[move] if move is not None else np.zeros(4))
    return np.array(actions), cells, np.array(starts)


def closed_loop(env, controller, episodes, seed):
    wins, unseen = 0, 0
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        controller.reset()
        done, reward = False, 0.0
        while not done:
            try:
                move = int(np.argmax(controller.act(f"c{obs}")))
            except enap.EnapError:
                # A cell the successful demonstrations never visited: no prior to follow.
                unseen += 1
                move = 0
            obs, reward, terminated, truncated, _ = env.step(move)
            done = terminated or truncated
        wins += reward > 0
    return wins, unseen


def main():
    env = gym.make("FrozenLake-v1", map_name="4x4", is_slippery=True)
    policy = optimal_policy(env)
    demos = record(env, policy, 300, seed=0)
    expert_wins = sum(ok for _, ok in demos)
    lo, hi = wilson(expert_wins, len(demos))
    print(f"expert: {expert_wins}/{len(demos)} episodes reach the goal, 95% interval [{lo:.3f}, {hi:.3f}]")

    actions, cells, starts = arrays(demos)
    everything = enap.learn_pmm(actions, inputs=cells, episode_starts=starts, seed=0)
    good = [d for d in demos if d[1]]
    actions, cells, starts = arrays(good)
    successes = enap.learn_pmm(actions, inputs=cells, episode_starts=starts, seed=0)
    print(f"PMM of all episodes: {everything.size} states; of the {len(good)} successful ones: {successes.size} states")

    # Closed loop, on episodes the demonstrations did not see (other seeds).
    wins, unseen = closed_loop(env, enap.Controller(successes), 300, seed=10_000)
    plo, phi = wilson(wins, 300)
    print(f"PMM controller: {wins}/300 reach the goal, 95% interval [{plo:.3f}, {phi:.3f}] ({unseen} steps on unseen cells)")
    # It plays the expert's moves, so it does as well as the expert, within the intervals.
    assert plo <= hi and lo <= phi, ((plo, phi), (lo, hi))
    assert wins > 0.5 * 300

    # The goal is reachable in the learned machine.
    reach = successes.check('Pmax=? [ F in = c15 ]')
    print(reach)
    assert reach.value[0] > 0.99

    # Safety: the agent is never on a hole. The expert slipped into some, so the PMM of every
    # episode has runs onto a hole; the counterexample names the demonstrations behind it.
    violated = everything.check_ltlf(never_in_a_hole(everything))
    print(violated)
    assert violated.holds is False
    last = violated.counterexample["steps"][-1]
    assert last["input"] in {f"c{h}" for h in HOLES}, last
    # Each demonstration step named as evidence is the expert standing on that hole.
    for ev in last["evidence"]:
        steps, reached_goal = demos[ev["episode"]]
        assert f"c{steps[ev['step']][0]}" == last["input"] and not reached_goal, ev
    # Successful episodes never stand on a hole: that PMM has no hole among its inputs at all.
    assert never_in_a_hole(successes) is None, successes.inputs
    # Both machines reach the goal only through c14.
    for model in (everything, successes):
        through = model.check_ltlf(GOAL_AFTER_C14)
        print(through)
        assert through.holds is True
    print("ok")


if __name__ == "__main__":
    sys.exit(main())
