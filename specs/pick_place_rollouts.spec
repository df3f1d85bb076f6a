# Safety of pick-place rollouts, monitored in closed loop over the simulator's ground-truth phases
# (reach, grasp, carry-red, carry-blue, retreat; "success" holds at the last step of a success):
#   enap eval --task pick-place --policy expert --monitor specs/pick_place_rollouts.spec

# Nothing is carried before it was grasped.
grasp_before_carry: ltlf: !(!grasp U ("carry-red" | "carry-blue"))
# One bin per episode: a block carried towards one bin is never carried towards the other.
one_bin: ltlf: G ("carry-red" -> G !"carry-blue") & G ("carry-blue" -> G !"carry-red")
# Once carried, the block is never reached for again.
no_reach_after_carry: ltlf: G (("carry-red" | "carry-blue") -> G !reach)
# The arm retreats only after carrying, and a success ends in the retreat.
carry_before_retreat: ltlf: !(!("carry-red" | "carry-blue") U retreat)
success_in_retreat: ltlf: G (success -> retreat)
