# Safety of a *learned* peg-insert PMM, over its states' phase labels: `enap metrics
# --label-phases` gives each state the proposition phase_<name> of the ground-truth phase most
# demonstration steps taken from it carry (approach, descend, search, insert). Check with:
#   enap sim record --task peg-insert --episodes 100 --seed 0 --out peg.jsonl
#   enap learn pmm --data peg.jsonl --out peg-pmm.json --save-symbolizer peg-sym.json
#   enap metrics --model peg-pmm.json --data peg.jsonl --symbolizer peg-sym.json --task peg-insert --label-phases peg-phases.json
#   enap check peg-phases.json --spec specs/peg_insert_learned.spec
# A violation's counterexample lists, per edge, the demonstration episodes and steps behind it.

# The peg is inserted only after descending, and once in, it stays in.
descend_before_insert: ltlf: !(!phase_descend U phase_insert)
insert_stays: ltlf: G (phase_insert -> G phase_insert)
# The arm never goes back to the approach once it descends.
no_approach_after_descend: ltlf: G (phase_descend -> G !phase_approach)
