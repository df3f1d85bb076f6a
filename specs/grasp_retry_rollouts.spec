# Safety of grasp-retry rollouts, monitored in closed loop over the simulator's ground-truth phases
# (reach, grasp, lift, carry, retreat; "success" holds at the last step of a success):
#   enap eval --task grasp-retry --policy expert --monitor specs/grasp_retry_rollouts.spec

# Every failed grasp (the block slips in the lift back to reach or grasp) is followed by a new grasp.
regrasp_after_slip: ltlf: G ((lift & X (reach | grasp)) -> X F grasp)
# Nothing is carried before it was lifted, and the arm retreats only after carrying.
lift_before_carry: ltlf: !(!lift U carry)
carry_before_retreat: ltlf: !(!carry U retreat)
# Once carried, the block is never reached for again.
no_reach_after_carry: ltlf: G (carry -> G !reach)
success_in_retreat: ltlf: G (success -> retreat)
# False on purpose: a grasp can slip in the lift and send the arm back to reaching (the retry);
# `enap eval --monitor` counts the episodes that retried this way.
never_slips_to_reach: ltlf: G (lift -> G !reach)
