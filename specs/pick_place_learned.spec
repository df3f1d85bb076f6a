# Safety of a *learned* pick-place PMM, over its states' phase labels: `enap metrics
# --label-phases` gives each state the proposition phase_<name> of the ground-truth phase most
# demonstration steps taken from it carry (reach, grasp, carry-red, carry-blue, retreat). Check:
#   enap sim record --task pick-place --episodes 100 --seed 0 --out pp.jsonl
#   enap learn pmm --data pp.jsonl --out pp-pmm.json --save-symbolizer pp-sym.json
#   enap metrics --model pp-pmm.json --data pp.jsonl --symbolizer pp-sym.json --task pick-place --label-phases pp-phases.json
#   enap check pp-phases.json --spec specs/pick_place_learned.spec
# A violation's counterexample lists, per edge, the demonstration episodes and steps behind it.

# Nothing is carried before it was grasped.
grasp_before_carry: ltlf: !(!phase_grasp U ("phase_carry-red" | "phase_carry-blue"))
# One bin per episode: a block carried towards one bin is never carried towards the other.
one_bin: ltlf: G ("phase_carry-red" -> G !"phase_carry-blue") & G ("phase_carry-blue" -> G !"phase_carry-red")
# Once carried, the block is never reached for again.
no_reach_after_carry: ltlf: G (("phase_carry-red" | "phase_carry-blue") -> G !phase_reach)
