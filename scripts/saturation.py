#!/usr/bin/env python3
"""How many distinct rows the extended L*'s observation table keeps as data grows (the paper's
Proposition C.1: a saturated, trained RNN maps histories of one phase to one point, so the
table should stop growing once every phase has been seen).

For one task of the bench it records demonstrations with the scripted expert, symbolizes them
once (HDBSCAN on all of them, so every share sees the same symbols), and for each share of the
episodes (the first 10/25/50/100 %) and each encoder runs `enap learn pmm --stats` and reads:

- `representatives`: |U|, the distinct rows (histories) the table keeps at the end;
- `states_before_pruning` and `states`: the hypothesis before and after stable-phase pruning;
- `transitions`, `rounds`, `encode_seconds` (training time included for rnn:train).

It prints a Markdown table (the one in the book's "Trained history encoder" chapter) and, with
--csv, writes the numbers. Stdlib only; needs an enap binary (`cargo build`, or
`cargo build --release` for speed).

Usage:
    python3 scripts/saturation.py --task pick-place --episodes 400 \\
        [--enap target/debug/enap] [--encoders window:1,random-rnn,rnn:train] \\
        [--shares 10,25,50,100] [--seed 0] [--csv out.csv]
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr}")
    return p


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--task", default="pick-place")
    ap.add_argument("--episodes", type=int, default=400)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--enap", default="target/debug/enap")
    ap.add_argument("--encoders", default="window:1,random-rnn,rnn:train")
    ap.add_argument("--shares", default="10,25,50,100")
    ap.add_argument("--csv")
    args = ap.parse_args()
    encoders = args.encoders.split(",")
    shares = [int(s) for s in args.shares.split(",")]
    rows = []
    with tempfile.TemporaryDirectory(prefix="enap-saturation-") as tmp:
        raw = os.path.join(tmp, "raw.jsonl")
        sym = os.path.join(tmp, "sym.jsonl")
        run([args.enap, "sim", "record", "--task", args.task, "--episodes", str(args.episodes),
             "--seed", str(args.seed), "--out", raw])
        info = run([args.enap, "symbolize", "--data", raw, "--out", sym]).stderr.strip()
        with open(sym) as f:
            lines = f.readlines()
        for share in shares:
            n = max(1, round(len(lines) * share / 100))
            part = os.path.join(tmp, f"part{share}.jsonl")
            with open(part, "w") as f:
                f.writelines(lines[:n])
            steps = sum(len(json.loads(l)["steps"]) for l in lines[:n])
            for enc in encoders:
                stats = os.path.join(tmp, "stats.json")
                run([args.enap, "learn", "pmm", "--data", part, "--encoder", enc, "--seed", str(args.seed),
                     "--out", os.path.join(tmp, "m.json"), "--stats", stats])
                with open(stats) as f:
                    s = json.load(f)
                rows.append({"share": share, "episodes": n, "steps": steps, "encoder": enc,
                             "representatives": s["representatives"],
                             "states_before_pruning": s["states_before_pruning"], "states": s["states"],
                             "transitions": s["transitions"], "rounds": s["rounds"],
                             "encode_seconds": round(s["encode_seconds"], 2)})
    print(f"{args.task}, {args.episodes} demonstrations (enap sim record --seed {args.seed}); {info}")
    print()
    print("| share | episodes | steps | encoder | rows kept (|U|) | states before pruning | states | edges | rounds | encode s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['share']}% | {r['episodes']} | {r['steps']} | `{r['encoder']}` | {r['representatives']} | "
              f"{r['states_before_pruning']} | {r['states']} | {r['transitions']} | {r['rounds']} | {r['encode_seconds']} |")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()
