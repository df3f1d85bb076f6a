# The first two properties are fine; the third names a proposition the model lacks, so enap
# must report it before printing any verdict.
loop: ltl: G F "goal" | G F "fail" | G !"goal"
reach: prob: Pmax=? [ F "goal" ]
typo: prob: P<=0.5 [ F "gaol" ]
