# Safety of drawer-sequence rollouts, monitored in closed loop over the simulator's ground-truth
# phases (open-drawer, pick, place, press-button, close-drawer; "success" at a success's last step):
#   enap eval --task drawer-sequence --policy expert --monitor specs/drawer_sequence_rollouts.spec

# The block is picked only once the drawer is open, the button pressed only after placing.
open_before_pick: ltlf: !(!"open-drawer" U pick)
place_before_button: ltlf: !(!place U "press-button")
# The sequence never goes back: nothing is picked after placing, the drawer is closed last.
no_pick_after_place: ltlf: G (place -> G !pick)
close_is_last: ltlf: G ("close-drawer" -> G "close-drawer")
success_closed: ltlf: G (success -> "close-drawer")
