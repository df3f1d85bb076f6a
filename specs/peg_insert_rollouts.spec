# Safety of peg-insert rollouts, monitored in closed loop over the simulator's ground-truth phases
# (approach, descend, search, insert; "success" holds at the last step of a success):
#   enap eval --task peg-insert --policy expert --monitor specs/peg_insert_rollouts.spec

# The peg is inserted only after descending, and once in, it stays in.
descend_before_insert: ltlf: !(!descend U insert)
insert_stays: ltlf: G (insert -> G insert)
# The arm never goes back to the approach once it descends; a search returns to descending.
no_approach_after_descend: ltlf: G (descend -> G !approach)
search_returns: ltlf: G (search -> F (descend | insert))
success_inserted: ltlf: G (success -> insert)
