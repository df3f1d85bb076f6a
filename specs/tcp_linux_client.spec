# Properties of examples/models/tcp_linux_client.dot (a learned TCP Linux client, from
# AALpy's DOT benchmark models).
# Check with: enap check examples/models/tcp_linux_client.dot --spec specs/tcp_linux_client.spec

# A SYN is only ever sent in answer to the application's CONNECT.
syn_on_connect: ltl: G (out = "SYN(FRESH,ZERO,0)" -> in = CONNECT)
# An RST from the peer is never answered.
rst_silent: ltl: G (in = "RST(V,V,0)" -> out = TIMEOUT)
# After sending SYN, a SYN+ACK is acknowledged.
handshake: ltl: G (out = "SYN(FRESH,ZERO,0)" -> X (in = "SYN+ACK(V,V,0)" -> out = "ACK(NEXT,NEXT,0)"))
# Violated: a CONNECT after CLOSE is ignored, so it is not always followed by a SYN.
connect_syn: ltl: G (in = CONNECT -> F out = "SYN(FRESH,ZERO,0)")
# Violated: some episode answers a SYN with SYN+ACK (simultaneous open after an RST).
no_syn_ack: ltlf: G out != "ACK+SYN(FRESH,NEXT,0)"
