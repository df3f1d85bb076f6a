# `P=?` on a model with choices needs an input distribution: bad input, reported first.
reach: prob: Pmax=? [ F "goal" ]
one: prob: P=? [ F "goal" ]
