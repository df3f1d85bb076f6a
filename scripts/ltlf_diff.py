#!/usr/bin/env python3
"""Differential test: enap's LTLf verdicts against flloat's on random formulas and traces.

    pip install flloat
    cargo build --release
    python3 scripts/ltlf_diff.py [--formulas 300] [--traces 40] [--seed 1] [--enap target/release/enap]

Every trace is a sequence of valuations of p, q, r. enap sees it as a run of a small PMM
whose 8 states carry the valuations (the state entered is the next valuation; the model whose
initial state carries the first valuation is used), so every position of the trace, the last
one included, carries its valuation, and enap monitors the replayed traces
(`enap check MODEL --ltlf F ... --traces FILE --json`). flloat evaluates the same formula on
the same trace. Prints the counts of agreements and lists disagreements; exit 1 on any.
"""
import argparse
import json
import os
import random
import subprocess
import sys
import tempfile

from flloat.parser.ltlf import LTLfParser

PROPS = ["p", "q", "r"]


def random_formula(rng, depth):
    if depth == 0 or rng.random() < 0.25:
        return rng.choice(PROPS + PROPS + ["true", "false"])
    a = random_formula(rng, depth - 1)
    k = rng.randrange(12)
    if k < 5:
        op = ["!", "X", "WX", "F", "G"][k]
        return f"{op}({a})"
    b = random_formula(rng, depth - 1)
    op = ["&", "|", "->", "<->", "U", "R", "&"][k - 5]
    return f"({a} {op} {b})"


def valuation(bits):
    return {p: bool(bits >> i & 1) for i, p in enumerate(PROPS)}


def model(initial):
    states = [{"id": v, "label": f"v{v}", "props": [p for i, p in enumerate(PROPS) if v >> i & 1]} for v in range(8)]
    transitions = [
        {"from": s, "input": f"go{t}", "output": None, "to": t, "prob": 1.0} for s in range(8) for t in range(8)
    ]
    return {"format": "enap.pmm", "version": 1, "initial": initial, "inputs": [f"go{t}" for t in range(8)],
            "outputs": [], "states": states, "transitions": transitions}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--formulas", type=int, default=300)
    ap.add_argument("--traces", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--depth", type=int, default=4)
    ap.add_argument("--enap", default="target/release/enap")
    args = ap.parse_args()
    if not os.path.exists(args.enap):
        args.enap = "target/debug/enap"
    rng = random.Random(args.seed)
    parser = LTLfParser()
    formulas = [random_formula(rng, args.depth) for _ in range(args.formulas)]
    # flloat has no `true`/`false` literals in every version: spell them with a proposition.
    flloat_text = [f.replace("true", "(p | !p)").replace("false", "(p & !p)") for f in formulas]
    parsed = [parser(t) for t in flloat_text]
    traces = [[rng.randrange(8) for _ in range(rng.randrange(1, 8))] for _ in range(args.traces)]
    enap_verdict = {}  # (formula index, trace index) -> bool
    with tempfile.TemporaryDirectory() as tmp:
        for first in range(8):
            group = [i for i, t in enumerate(traces) if t[0] == first]
            if not group:
                continue
            mpath = os.path.join(tmp, f"m{first}.json")
            tpath = os.path.join(tmp, f"t{first}.jsonl")
            with open(mpath, "w") as fh:
                json.dump(model(first), fh)
            with open(tpath, "w") as fh:
                for i in group:
                    steps = [{"input": f"go{v}"} for v in traces[i][1:]]
                    fh.write(json.dumps({"id": str(i), "steps": steps}) + "\n")
            cmd = [args.enap, "check", mpath, "--traces", tpath, "--json"]
            for f in formulas:
                cmd += ["--ltlf", f]
            out = subprocess.run(cmd, capture_output=True, text=True)
            if out.returncode not in (0, 1):
                sys.exit(f"enap failed ({out.returncode}): {out.stderr}")
            for fi, line in enumerate(out.stdout.splitlines()):
                obj = json.loads(line)
                bad = set(obj["counterexample"]["violating_traces"]) if obj["counterexample"] else set()
                for i in group:
                    enap_verdict[(fi, i)] = str(i) not in bad
    agree = disagree = 0
    holds = 0
    for fi, f in enumerate(parsed):
        for ti, t in enumerate(traces):
            expected = bool(f.truth([valuation(v) for v in t], 0))
            got = enap_verdict[(fi, ti)]
            holds += expected
            if expected == got:
                agree += 1
            else:
                disagree += 1
                if disagree <= 10:
                    print(f"DISAGREE: {formulas[fi]} on {[valuation(v) for v in t]}: flloat {expected}, enap {got}")
    total = agree + disagree
    print(json.dumps({"formulas": len(formulas), "traces": len(traces), "checks": total, "agree": agree,
                      "disagree": disagree, "flloat_true": holds}))
    sys.exit(1 if disagree else 0)


if __name__ == "__main__":
    main()
