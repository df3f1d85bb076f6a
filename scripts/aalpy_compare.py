#!/usr/bin/env python3
"""Compare enap's active learners with AALpy's on the same models, on this machine, in one run.

Needs AALpy 2.0.0 (this script installs nothing):

    pip install aalpy==2.0.0

and a release build of enap (`cargo build --release`). For every deterministic model of the
suite it runs `enap bench active` (L*, KV, L#; perfect oracle; queries counted after the cache)
and AALpy's `run_Lstar` (Rivest-Schapire), `run_KV` (Rivest-Schapire) and `run_Lsharp` (default
rules: separating-sequence extension, ADS separation) with `PerfectKnowledgeEqOracle` and
AALpy's cache, then prints one row per (model, algorithm) with both tools' membership queries
and seconds, and their ratios. With --reference it also compares enap's membership queries with
a CSV of AALpy figures (`mq_learning`, perfect oracle), e.g. ../shared/reference/aalpy_mealy_bench.csv.

Usage:
    python3 scripts/aalpy_compare.py --suite ../shared/benchmarks/aalpy-dotmodels \\
        [--enap target/release/enap] [--reference ../shared/reference/aalpy_mealy_bench.csv] \\
        [--markdown OUT.md]
"""

import argparse
import csv
import io
import os
import subprocess
import sys
import tempfile
import time

ALGORITHMS = ["lstar", "kv", "lsharp"]
REFERENCE_NAMES = {"lstar": "lstar_rs", "kv": "kv_rs", "lsharp": "lsharp"}


def run_enap(enap, suite):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "enap.csv")
        cmd = [enap, "bench", "active", "--suite", suite, "--algorithms", ",".join(ALGORITHMS),
               "--oracle", "perfect", "--csv", out]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(out, newline="") as f:
            return list(csv.DictReader(f))


def run_aalpy(path, kind, algorithm):
    from aalpy.learning_algs import run_KV, run_Lsharp, run_Lstar
    from aalpy.oracles import PerfectKnowledgeEqOracle
    from aalpy.SULs import AutomatonSUL
    from aalpy.utils import load_automaton_from_file

    model = load_automaton_from_file(path, kind)
    alphabet = model.get_input_alphabet()
    sul = AutomatonSUL(model)
    eq = PerfectKnowledgeEqOracle(alphabet, sul, model)
    start = time.perf_counter()
    if algorithm == "lstar":
        learned, info = run_Lstar(alphabet, sul, eq, kind, cex_processing="rs", return_data=True, print_level=0)
    elif algorithm == "kv":
        learned, info = run_KV(alphabet, sul, eq, kind, cex_processing="rs", return_data=True, print_level=0)
    else:
        learned, info = run_Lsharp(alphabet, sul, eq, kind, return_data=True, print_level=0)
    seconds = time.perf_counter() - start
    return {"states": learned.size, "mq": info["queries_learning"], "steps": info["steps_learning"],
            "seconds": seconds}


def ratio(a, b):
    return f"{a / b:.2f}" if b else "-"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--suite", required=True, help="folder of models (searched recursively)")
    ap.add_argument("--enap", default="target/release/enap", help="the enap binary")
    ap.add_argument("--reference", help="CSV of AALpy figures to compare membership queries with")
    ap.add_argument("--markdown", help="also write the tables as Markdown to this file")
    args = ap.parse_args()
    try:
        import aalpy  # noqa: F401
    except ImportError:
        sys.exit("AALpy is not installed: pip install aalpy==2.0.0")

    enap_rows = run_enap(args.enap, args.suite)
    lines = []
    header = ("| model | algorithm | states | enap MQ | AALpy MQ | MQ ratio | enap s | AALpy s | speed-up |\n"
              "|---|---|---:|---:|---:|---:|---:|---:|---:|")
    lines.append(header)
    totals = {a: [0, 0, 0.0, 0.0] for a in ALGORITHMS}
    for r in enap_rows:
        path = os.path.join(args.suite, r["model"])
        a = r["algorithm"]
        try:
            theirs = run_aalpy(path, r["type"], a)
        except Exception as e:  # AALpy's loader rejects a few files enap reads
            print(f"AALpy cannot run {r['model']} ({a}): {e}", file=sys.stderr)
            continue
        mine_mq, mine_s = int(r["membership_queries"]), float(r["total_seconds"])
        t = totals[a]
        t[0] += mine_mq
        t[1] += theirs["mq"]
        t[2] += mine_s
        t[3] += theirs["seconds"]
        ok = "" if r["equivalent"] == "true" and int(r["states"]) == theirs["states"] else " (!)"
        lines.append(f"| {r['model']} | {a} | {r['states']}{ok} | {mine_mq} | {theirs['mq']} | "
                     f"{ratio(mine_mq, theirs['mq'])} | {mine_s:.4f} | {theirs['seconds']:.4f} | "
                     f"{ratio(theirs['seconds'], mine_s)}x |")
    lines.append("")
    lines.append("| algorithm | enap MQ | AALpy MQ | MQ ratio | enap s | AALpy s | speed-up |")
    lines.append("|---|---:|---:|---:|---:|---:|---:|")
    for a in ALGORITHMS:
        m, t, ms, ts = totals[a]
        lines.append(f"| {a} | {m} | {t} | {ratio(m, t)} | {ms:.3f} | {ts:.3f} | {ratio(ts, ms)}x |")

    if args.reference:
        lines.append("")
        lines += compare_reference(enap_rows, args.reference)

    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text)


def compare_reference(enap_rows, reference):
    ref = {}
    with open(reference, newline="") as f:
        for r in csv.DictReader(f):
            if r["eq_oracle"] == "perfect":
                ref[(r["model"], r["algorithm"])] = int(r["mq_learning"])
    out = ["| algorithm | models | enap MQ <= reference | models where enap MQ > reference (enap / reference) |",
           "|---|---:|---:|---|"]
    for a in ALGORITHMS:
        rows = [r for r in enap_rows if r["algorithm"] == a and (r["model"], REFERENCE_NAMES[a]) in ref]
        worse = []
        for r in rows:
            mine, theirs = int(r["membership_queries"]), ref[(r["model"], REFERENCE_NAMES[a])]
            if mine > theirs:
                worse.append(f"{r['model']} ({mine} / {theirs})")
        out.append(f"| {a} | {len(rows)} | {len(rows) - len(worse)} | {'; '.join(worse) or '-'} |")
    models = sorted({r["model"] for r in enap_rows if any(k[0] == r["model"] for k in ref)})
    mine_totals = {a: sum(int(r["membership_queries"]) for r in enap_rows if r["algorithm"] == a and r["model"] in models)
                   for a in ALGORITHMS}
    ref_algorithms = sorted({alg for (_, alg) in ref})
    ref_totals = {alg: sum(ref.get((m, alg), 0) for m in models) for alg in ref_algorithms}
    best_mine = min(mine_totals, key=mine_totals.get)
    best_ref = min(ref_totals, key=ref_totals.get)
    out.append("")
    out.append(f"Suite totals over {len(models)} models: enap " +
               ", ".join(f"{a} {v}" for a, v in mine_totals.items()) + "; AALpy reference " +
               ", ".join(f"{a} {v}" for a, v in ref_totals.items()) + ".")
    out.append(f"Best learner: enap {best_mine} {mine_totals[best_mine]} vs AALpy {best_ref} {ref_totals[best_ref]}.")
    return out


if __name__ == "__main__":
    main()
