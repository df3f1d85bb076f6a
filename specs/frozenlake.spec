# Properties of the FrozenLake PMM learned by extended L* from the two demonstrations of the ENAP
# paper's appendix (examples/models/frozenlake.json, made by
# `enap learn pmm --data examples/data/frozenlake.jsonl --encoder random-rnn --action-check mean`).
# Check with: enap check examples/models/frozenlake.json --spec specs/frozenlake.spec
# Inputs are the cells the agent observes (c0 start, c15 goal).

# Finite runs may stop at any step, so these are safety properties of every prefix.
# A run that went right at the decision point never goes down to c13 (the paths do not cross).
no_crossing: ltlf: G (in = c10 -> G !(in = c13))
# The goal is never reached without passing c14, where both paths meet.
goal_after_c14: ltlf: !(!(in = c14) U in = c15)
# The controller can always reach the goal cell (`--witness` adds the scheduler, its value check
# and the most probable path, with the demonstration steps behind each edge).
reach_goal: prob: Pmax=? [ F in = c15 ]
# Violated on purpose: not every demonstration goes down at the decision point (τ2 goes right).
never_right: ltlf: G !(in = c10)
