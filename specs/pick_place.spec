# Properties of the pick-and-place PMM that `enap learn pmm` learns from the features of
# examples/data/pick-place-features.jsonl (symbolized by HDBSCAN first; the clusters are numbered
# by first appearance: c0 reach, c1 grasp, c2 lift, c3 place, c4 release).
# Check with:
#   enap learn pmm --data examples/data/pick-place-features.jsonl --out pp.json
#   enap check pp.json --spec specs/pick_place.spec

# Nothing is placed before something was grasped, nor released before it was lifted.
grasp_before_place: ltlf: !(!(in = c1) U in = c3)
lift_before_release: ltlf: !(!(in = c2) U in = c4)
# Once lifted, the object is never reached for again.
no_reach_after_lift: ltlf: G (in = c2 -> G !(in = c0))
# The controller can always get to releasing the object.
release_reachable: prob: Pmax=? [ F in = c4 ]
# Violated on purpose: a grasp can fail and send the arm back to reaching (the retry loop); the
# counterexample names the demonstration steps behind that edge.
grasp_never_fails: ltlf: G (in = c1 -> G !(in = c0))
