# The golden Markov chain of tests/check_cli.rs (examples/models/req_ack_chain.json):
# G(req -> F ack) holds with probability 1, yet fails on the path that stays in s0.
response: ltl: G ("req" -> F "ack")
fair: ltl: G F "req"
ack_then_req: ltl: G ("ack" -> X "req")
