# a comment
response: ltl: G ("req" -> F "ack")
ltlf: F (in = step & X out = o)
reach: prob: Pmax>=0.5 [ "req" U<=3 "ack" ]
