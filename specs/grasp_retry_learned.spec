# Safety of a *learned* grasp-retry PMM, over its states' phase labels: `enap metrics
# --label-phases` gives each state the proposition phase_<name> of the ground-truth phase most
# demonstration steps taken from it carry (reach, grasp, lift, carry, retreat). Check:
#   enap sim record --task grasp-retry --episodes 100 --seed 0 --out gr.jsonl
#   enap learn pmm --data gr.jsonl --out gr-pmm.json --save-symbolizer gr-sym.json
#   enap metrics --model gr-pmm.json --data gr.jsonl --symbolizer gr-sym.json --task grasp-retry --label-phases gr-phases.json
#   enap check gr-phases.json --spec specs/grasp_retry_learned.spec
# A violation's counterexample lists, per edge, the demonstration episodes and steps behind it.

# Every failed grasp (a slip from the lift back to reach or grasp) is followed by a new grasp.
regrasp_after_slip: ltlf: G ((phase_lift & X (phase_reach | phase_grasp)) -> X F phase_grasp)
# Nothing is carried before it was lifted; once carried, the block is never reached for again.
lift_before_carry: ltlf: !(!phase_lift U phase_carry)
no_reach_after_carry: ltlf: G (phase_carry -> G !phase_reach)
