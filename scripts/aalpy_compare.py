#!/usr/bin/env python3
"""Compare enap's active learners with AALpy's on the same models, on this machine, in one run.

Needs AALpy 2.0.0 (this script installs nothing):

    pip install aalpy==2.0.0

and a release build of enap (`cargo build --release`). Both sides measure the same thing: the
learning run in-process, with the perfect oracle and the cache on, excluding model loading and
process start.

- enap: `enap bench active --suite DIR --algorithms lstar,kv,lsharp --oracle perfect --repeat N
  --csv OUT`; its `total_seconds` is the experiment loop (learner, cache, counters and perfect
  oracle), the fastest of N runs.
- AALpy: `time.perf_counter()` around `run_Lstar` (Rivest-Schapire), `run_KV` (Rivest-Schapire)
  and `run_Lsharp` (default rules) with `PerfectKnowledgeEqOracle` and AALpy's cache, the
  fastest of up to N runs (fewer when the runs so far took more than --budget seconds).
  AALpy is given the inputs in enap's order (natural order: `2 < 10`, as enap's DOT reader
  sorts them), so both tools try inputs in the same order and their query counts compare;
  AALpy's loader order would change its counts (e.g. KV on tcp_server_windows_trans asks
  2,233 queries in loader order and 2,399, the reference figure, in sorted order).

It prints one row per (model, algorithm) with both tools' membership queries and seconds and
the speed-up, then the totals per algorithm, the largest models, and the load average before
and after. With --reference it also compares enap's membership queries with a CSV of AALpy
figures (`mq_learning`, perfect oracle), e.g. benches/reference/aalpy_mealy_bench.csv.

With --cli it times the path a user takes instead: for each (model, algorithm), one `enap learn
active --target M --type T --algorithm A --oracle perfect --stats S.json` in a fresh process
(the first and only run; its `total_seconds` is the learning run from the loaded model), next to
the bench fast path's first run (`enap bench active --repeat 1` on that model and algorithm
alone, also in a fresh process) and AALpy, all in the same run; with --processes N each enap
figure is the fastest of N such fresh processes.

Usage:
    python3 scripts/aalpy_compare.py --suite examples/models/aalpy \\
        [--enap target/release/enap] [--repeat 5] [--budget 1.0] [--cli [--processes N]] \\
        [--reference benches/reference/aalpy_mealy_bench.csv] [--markdown OUT.md]
"""

import argparse
import csv
import functools
import os
import statistics
import subprocess
import sys
import tempfile
import time

ALGORITHMS = ["lstar", "kv", "lsharp"]
NAMES = {"lstar": "L*", "kv": "KV", "lsharp": "L#"}
REFERENCE_NAMES = {"lstar": "lstar_rs", "kv": "kv_rs", "lsharp": "lsharp"}


def run_enap(enap, suite, repeat):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "enap.csv")
        cmd = [enap, "bench", "active", "--suite", suite, "--algorithms", ",".join(ALGORITHMS),
               "--oracle", "perfect", "--repeat", str(repeat), "--csv", out]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(out, newline="") as f:
            return list(csv.DictReader(f))


def run_enap_bench_fresh(enap, path, algorithm):
    """`enap bench active --repeat 1` on this one model and algorithm in a fresh process (a
    suite of one file), so that the bench figure is a first run as the CLI's is: in a suite run
    every model after the first finds the allocator and the code already warm."""
    with tempfile.TemporaryDirectory() as tmp:
        os.symlink(os.path.abspath(path), os.path.join(tmp, os.path.basename(path)))
        out = os.path.join(tmp, "enap.csv")
        cmd = [enap, "bench", "active", "--suite", tmp, "--algorithms", algorithm,
               "--oracle", "perfect", "--repeat", "1", "--csv", out]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(out, newline="") as f:
            (row,) = list(csv.DictReader(f))
            return row


def run_enap_cli(enap, path, kind, algorithm):
    """One `enap learn active` in a fresh process: its --stats (total_seconds, queries, ...)."""
    import json
    with tempfile.TemporaryDirectory() as tmp:
        stats, out = os.path.join(tmp, "stats.json"), os.path.join(tmp, "learned.dot")
        cmd = [enap, "learn", "active", "--target", path, "--type", kind, "--algorithm", algorithm,
               "--oracle", "perfect", "--stats", stats, "--out", out]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(stats) as f:
            return json.load(f)


def natural_cmp(a, b):
    """enap's order of symbol names (src/io/dot/text.rs, natural_cmp): runs of digits compare
    by value, other characters one by one; ties fall back to plain string order."""
    x, y = a, b
    while True:
        if not x or not y:
            if not x and not y:
                return (a > b) - (a < b)
            return -1 if not x else 1
        if x[0].isdigit() and y[0].isdigit() and x[0].isascii() and y[0].isascii():
            lx = next((i for i, c in enumerate(x) if not (c.isascii() and c.isdigit())), len(x))
            ly = next((i for i, c in enumerate(y) if not (c.isascii() and c.isdigit())), len(y))
            nx, ny = x[:lx].lstrip("0"), y[:ly].lstrip("0")
            if (len(nx), nx) != (len(ny), ny):
                return -1 if (len(nx), nx) < (len(ny), ny) else 1
            x, y = x[lx:], y[ly:]
        else:
            if x[0] != y[0]:
                return -1 if x[0] < y[0] else 1
            x, y = x[1:], y[1:]


def run_aalpy(path, kind, algorithm, repeat, budget):
    """The fastest of up to `repeat` learning runs (stopping once `budget` seconds are spent)."""
    from aalpy.learning_algs import run_KV, run_Lsharp, run_Lstar
    from aalpy.oracles import PerfectKnowledgeEqOracle
    from aalpy.SULs import AutomatonSUL
    from aalpy.utils import load_automaton_from_file

    model = load_automaton_from_file(path, kind)
    alphabet = sorted(model.get_input_alphabet(), key=lambda s: functools.cmp_to_key(natural_cmp)(str(s)))
    times, spent = [], 0.0
    while len(times) < repeat and (not times or spent < budget):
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
        times.append(seconds)
        spent += seconds
    return {"states": learned.size, "mq": info["queries_learning"], "seconds": min(times), "runs": len(times)}


def ratio(a, b):
    return f"{a / b:.2f}" if b else "-"


def speedup(aalpy_s, enap_s):
    return f"{aalpy_s / enap_s:.0f}x" if enap_s > 0 else "-"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--suite", required=True, help="folder of models (searched recursively)")
    ap.add_argument("--enap", default="target/release/enap", help="the enap binary")
    ap.add_argument("--repeat", type=int, default=5, help="runs per (model, algorithm); the fastest counts")
    ap.add_argument("--budget", type=float, default=1.0,
                    help="stop repeating an AALpy run once its runs took this many seconds")
    ap.add_argument("--largest", type=int, default=6, help="list this many largest models apart")
    ap.add_argument("--reference", help="CSV of AALpy figures to compare membership queries with")
    ap.add_argument("--markdown", help="also write the tables as Markdown to this file")
    ap.add_argument("--cli", action="store_true",
                    help="time `enap learn active` (one run in a fresh process) next to `enap bench active "
                         "--repeat 1` and AALpy")
    ap.add_argument("--processes", type=int, default=1,
                    help="with --cli: start each enap run this many times (each a first run in a fresh process) "
                         "and keep the fastest")
    args = ap.parse_args()
    try:
        import aalpy  # noqa: F401
    except ImportError:
        sys.exit("AALpy is not installed: pip install aalpy==2.0.0")

    if args.cli:
        cli_main(args)
        return
    load_before = os.getloadavg()
    enap_rows = run_enap(args.enap, args.suite, args.repeat)
    measured = []
    for r in enap_rows:
        path = os.path.join(args.suite, r["model"])
        try:
            theirs = run_aalpy(path, r["type"], r["algorithm"], args.repeat, args.budget)
        except Exception as e:  # AALpy's loader rejects a few files enap reads
            print(f"AALpy cannot run {r['model']} ({r['algorithm']}): {e}", file=sys.stderr)
            continue
        measured.append((r, theirs))
    load_after = os.getloadavg()

    lines = ["| model | algorithm | states | enap MQ | AALpy MQ | MQ ratio | enap s | AALpy s | speed-up |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    totals = {a: [0, 0, 0.0, 0.0, []] for a in ALGORITHMS}
    for r, theirs in measured:
        a = r["algorithm"]
        mine_mq, mine_s = int(r["membership_queries"]), float(r["total_seconds"])
        t = totals[a]
        t[0] += mine_mq
        t[1] += theirs["mq"]
        t[2] += mine_s
        t[3] += theirs["seconds"]
        if mine_s > 0:
            t[4].append(theirs["seconds"] / mine_s)
        ok = "" if r["equivalent"] == "true" and int(r["states"]) == theirs["states"] else " (!)"
        lines.append(f"| {r['model']} | {NAMES[a]} | {r['states']}{ok} | {mine_mq} | {theirs['mq']} | "
                     f"{ratio(mine_mq, theirs['mq'])} | {mine_s:.6f} | {theirs['seconds']:.6f} | "
                     f"{speedup(theirs['seconds'], mine_s)} |")
    lines.append("")
    lines.append(f"Suite totals ({len(measured) // len(ALGORITHMS)} models; fastest of up to {args.repeat} runs each):")
    lines.append("")
    lines.append("| learner | enap MQ | AALpy MQ | enap s | AALpy s | speed-up (totals) | median per-model speed-up |")
    lines.append("|---|---:|---:|---:|---:|---:|---:|")
    for a in ALGORITHMS:
        m, t, ms, ts, per = totals[a]
        med = f"{statistics.median(per):.0f}x" if per else "-"
        lines.append(f"| {NAMES[a]} | {m:,} | {t:,} | {ms:.4f} | {ts:.3f} | {speedup(ts, ms)} | {med} |")

    sizes = sorted({(int(r["states"]), r["model"]) for r, _ in measured}, reverse=True)[: args.largest]
    lines.append("")
    lines.append("Largest models:")
    lines.append("")
    lines.append("| model | states | " + " | ".join(f"{NAMES[a]} enap s | {NAMES[a]} AALpy s | {NAMES[a]} speed-up"
                                                  for a in ALGORITHMS) + " |")
    lines.append("|---|---:|" + "---:|---:|---:|" * len(ALGORITHMS))
    for states, model in sizes:
        cells = []
        for a in ALGORITHMS:
            hit = [(r, th) for r, th in measured if r["model"] == model and r["algorithm"] == a]
            if hit:
                r, th = hit[0]
                mine = float(r["total_seconds"])
                cells.append(f"{mine:.4f} | {th['seconds']:.4f} | {speedup(th['seconds'], mine)}")
            else:
                cells.append("- | - | -")
        lines.append(f"| {model} | {states} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("Load average (1, 5, 15 min) before: " + ", ".join(f"{x:.2f}" for x in load_before)
                 + "; after: " + ", ".join(f"{x:.2f}" for x in load_after) + ".")

    if args.reference:
        lines.append("")
        lines += compare_reference(enap_rows, args.reference)

    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text)


def cli_main(args):
    """The --cli mode: the CLI path, the bench path's first run and AALpy, side by side."""
    load_before = os.getloadavg()
    # Each figure is a first run in a fresh process (the bench's too: one process per model and
    # algorithm); with --processes N, the fastest of N such processes (on a shared machine a
    # process is often preempted mid-run). The suite run only lists the models and their types.
    bench_rows = run_enap(args.enap, args.suite, 1)
    measured = []
    for r in bench_rows:
        path = os.path.join(args.suite, r["model"])
        fresh = [run_enap_bench_fresh(args.enap, path, r["algorithm"]) for _ in range(args.processes)]
        r["total_seconds"] = str(min(float(f["total_seconds"]) for f in fresh))
        runs = [run_enap_cli(args.enap, path, r["type"], r["algorithm"]) for _ in range(args.processes)]
        cli = min(runs, key=lambda c: c["total_seconds"])
        if int(cli["membership_queries"]) != int(r["membership_queries"]):
            sys.exit(f"{r['model']} ({r['algorithm']}): learn active asked {cli['membership_queries']} queries, "
                     f"bench active {r['membership_queries']}")
        try:
            theirs = run_aalpy(path, r["type"], r["algorithm"], args.repeat, args.budget)
        except Exception as e:  # AALpy's loader rejects a few files enap reads
            print(f"AALpy cannot run {r['model']} ({r['algorithm']}): {e}", file=sys.stderr)
            continue
        measured.append((r, cli, theirs))
    load_after = os.getloadavg()

    lines = ["| model | algorithm | states | MQ | learn active s | bench active s (first run) | learn / bench | "
             "AALpy s | speed-up (learn active) | speed-up (bench) |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    totals = {a: [0.0, 0.0, 0.0] for a in ALGORITHMS}
    worst = 0.0
    for r, cli, theirs in measured:
        a = r["algorithm"]
        mine, bench, aalpy_s = float(cli["total_seconds"]), float(r["total_seconds"]), theirs["seconds"]
        t = totals[a]
        t[0] += mine
        t[1] += bench
        t[2] += aalpy_s
        worst = max(worst, mine / bench if bench > 0 else 0.0)
        ok = "" if cli["equivalent_to_target"] and int(r["states"]) == theirs["states"] else " (!)"
        lines.append(f"| {r['model']} | {NAMES[a]} | {r['states']}{ok} | {cli['membership_queries']} | {mine:.6f} | "
                     f"{bench:.6f} | {ratio(mine, bench)} | {aalpy_s:.6f} | {speedup(aalpy_s, mine)} | "
                     f"{speedup(aalpy_s, bench)} |")
    lines.append("")
    lines.append(f"Totals ({len(measured) // len(ALGORITHMS)} models; enap: first run in a fresh process, fastest of "
                 f"{args.processes} processes; AALpy: fastest of up to {args.repeat} runs):")
    lines.append("")
    lines.append("| learner | learn active s | bench active s | AALpy s | speed-up (learn active) | speed-up (bench) |")
    lines.append("|---|---:|---:|---:|---:|---:|")
    for a in ALGORITHMS:
        mine, bench, aalpy_s = totals[a]
        lines.append(f"| {NAMES[a]} | {mine:.4f} | {bench:.4f} | {aalpy_s:.3f} | {speedup(aalpy_s, mine)} | "
                     f"{speedup(aalpy_s, bench)} |")
    lines.append("")
    lines.append(f"Largest learn active / bench active ratio: {worst:.2f}.")
    lines.append("Load average (1, 5, 15 min) before: " + ", ".join(f"{x:.2f}" for x in load_before)
                 + "; after: " + ", ".join(f"{x:.2f}" for x in load_after) + ".")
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
        out.append(f"| {NAMES[a]} | {len(rows)} | {len(rows) - len(worse)} | {'; '.join(worse) or '-'} |")
    models = sorted({r["model"] for r in enap_rows if any(k[0] == r["model"] for k in ref)})
    mine_totals = {a: sum(int(r["membership_queries"]) for r in enap_rows if r["algorithm"] == a and r["model"] in models)
                   for a in ALGORITHMS}
    ref_algorithms = sorted({alg for (_, alg) in ref})
    ref_totals = {alg: sum(ref.get((m, alg), 0) for m in models) for alg in ref_algorithms}
    best_mine = min(mine_totals, key=mine_totals.get)
    best_ref = min(ref_totals, key=ref_totals.get)
    out.append("")
    out.append(f"Suite totals over {len(models)} models: enap " +
               ", ".join(f"{NAMES[a]} {v:,}" for a, v in mine_totals.items()) + "; AALpy reference " +
               ", ".join(f"{a} {v:,}" for a, v in ref_totals.items()) + ".")
    out.append(f"Best learner: enap {NAMES[best_mine]} {mine_totals[best_mine]:,} vs AALpy {best_ref} "
               f"{ref_totals[best_ref]:,}.")
    return out


if __name__ == "__main__":
    main()
