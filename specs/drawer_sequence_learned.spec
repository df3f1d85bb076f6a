# Safety of a *learned* drawer-sequence PMM, over its states' phase labels: `enap metrics
# --label-phases` gives each state the proposition phase_<name> of the ground-truth phase most
# demonstration steps taken from it carry (open-drawer, pick, place, press-button, close-drawer):
#   enap sim record --task drawer-sequence --episodes 100 --seed 0 --out ds.jsonl
#   enap learn pmm --data ds.jsonl --out ds-pmm.json --save-symbolizer ds-sym.json
#   enap metrics --model ds-pmm.json --data ds.jsonl --symbolizer ds-sym.json --task drawer-sequence --label-phases ds-phases.json
#   enap check ds-phases.json --spec specs/drawer_sequence_learned.spec
# A violation's counterexample lists, per edge, the demonstration episodes and steps behind it.

# The block is picked only once the drawer is open, the button pressed only after placing.
open_before_pick: ltlf: !(!"phase_open-drawer" U phase_pick)
place_before_button: ltlf: !(!phase_place U "phase_press-button")
# The sequence never goes back: nothing is picked after placing, nor the drawer opened after closing.
no_pick_after_place: ltlf: G (phase_place -> G !phase_pick)
no_open_after_close: ltlf: G ("phase_close-drawer" -> G !"phase_open-drawer")
