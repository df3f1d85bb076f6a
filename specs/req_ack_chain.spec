# The golden Markov chain of tests/check_cli.rs (examples/models/req_ack_chain.json):
# G(req -> F ack) holds with probability 1, yet fails on the path that stays in s0.
response: ltl: G ("req" -> F "ack")
fair: ltl: G F "req"
ack_then_req: ltl: G ("ack" -> X "req")
# ack is reached with probability 1 (and within 2 steps with probability 3/4).
reach_ack: prob: P>=1 [ F "ack" ]
ack_in_2: prob: P>=0.75 [ F<=2 "ack" ]
