#!/usr/bin/env python3
"""Compare enap's probabilistic engine with Storm (stormpy, `pip install stormpy`).

Modes:

  scale         Random MDP (default 1,000,000 states, 6,000,000 transitions): enap's sound
                Pmax(F goal) (`enap bench prob`) against Storm on the same model (exported in the
                explicit .tra/.lab format), each in its own process under /usr/bin/time -v, so
                wall time and maximum resident set size are measured the same way.
                Storm runs twice: with its library default (value iteration, not sound) and
                with stormpy's sound environment.
  files         The user's path, end to end from a file: the same random MDP written as enap
                JSON and as Storm's DRN (`enap bench prob --export-explicit`, then `enap convert`),
                then, each in its own process under /usr/bin/time -v: `enap check M.drn --prob
                'Pmax=? [ F "goal" ]'`, the same from M.json, and stormpy loading M.drn and checking
                the same property (sound environment, and sound value iteration). The files are
                deleted afterwards.
  differential  Random PMMs exported by enap's PRISM writer (`enap bench prob --differential`):
                Pmax/Pmin [F "goal"] and [F<=k "goal"]; enap and Storm (sound, precision 1e-9)
                must agree within 1e-6.
  storm-check   (internal) load and check one explicit model in this process; prints JSON.

Examples:
  python3 scripts/storm_compare.py scale --enap target/release/enap
  python3 scripts/storm_compare.py files --enap target/release/enap
  python3 scripts/storm_compare.py differential --enap target/release/enap --count 50
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time


def timed(cmd):
    """Runs cmd under /usr/bin/time -v; returns (stdout, wall seconds, max RSS in MB)."""
    p = subprocess.run(["/usr/bin/time", "-v"] + cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"command failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr}")
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", p.stderr).group(1)
    parts = [float(x) for x in wall.split(":")]
    seconds = sum(v * 60 ** i for i, v in enumerate(reversed(parts)))
    rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1))
    user = float(re.search(r"User time \(seconds\): (\S+)", p.stderr).group(1))
    return p.stdout, seconds, rss_kb / 1024.0, user


def storm_check(args):
    import stormpy

    t0, c0 = time.perf_counter(), time.process_time()
    model = stormpy.build_model_from_explicit(args.tra, args.lab)
    t1, c1 = time.perf_counter(), time.process_time()
    prop = stormpy.parse_properties(args.query)[0]
    if args.sound:
        env = stormpy.environments.sound()
    else:
        env = stormpy.Environment()  # Storm's own default: value iteration, relative 1e-6
    result = stormpy.model_checking(model, prop, only_initial_states=True, environment=env)
    t2, c2 = time.perf_counter(), time.process_time()
    init = model.initial_states[0]
    print(json.dumps({
        "states": model.nr_states,
        "transitions": model.nr_transitions,
        "value": result.get_value(init),
        "load_seconds": t1 - t0,
        "check_seconds": t2 - t1,
        "load_cpu_seconds": c1 - c0,
        "check_cpu_seconds": c2 - c1,
    }))


def storm_check_drn(args):
    import stormpy
    import stormpy.developer as dev

    t0 = time.perf_counter()
    model = stormpy.build_model_from_drn(args.drn)
    t1 = time.perf_counter()
    prop = stormpy.parse_properties(args.query)[0]
    env = stormpy.environments.sound()
    if args.method == "svi":
        solver = env.solver() if callable(env.solver) else env.solver
        minmax = solver.min_max() if callable(solver.min_max) else solver.min_max
        minmax.method = dev.MinMaxMethod.SOUND_VALUE_ITERATION
    result = stormpy.model_checking(model, prop, only_initial_states=True, environment=env)
    t2 = time.perf_counter()
    print(json.dumps({
        "states": model.nr_states,
        "transitions": model.nr_transitions,
        "value": result.get_value(model.initial_states[0]),
        "load_seconds": t1 - t0,
        "check_seconds": t2 - t1,
    }))


def load():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def files(args):
    query = 'Pmax=? [ F "goal" ]'
    common = ["--states", str(args.states), "--transitions", str(args.transitions), "--seed", str(args.seed)]
    with tempfile.TemporaryDirectory(dir=args.dir) as d:
        prefix = os.path.join(d, "mdp")
        subprocess.run([args.enap, "bench", "prob", "--export-explicit", prefix] + common, check=True,
                       capture_output=True)
        drn, js = os.path.join(d, "M.drn"), os.path.join(d, "M.json")
        for out in [drn, js]:
            subprocess.run([args.enap, "convert", prefix + ".tra", "-o", out], check=True, capture_output=True)
        for f in [prefix + ".tra", prefix + ".lab"]:
            os.remove(f)
        sizes = {f: os.path.getsize(f) / 1e6 for f in [drn, js]}
        print(f"load before: {load()}")
        rows = []
        for _ in range(args.repeat):
            for name, f in [("enap check M.drn", drn), ("enap check M.json", js)]:
                out, wall, rss, user = timed([args.enap, "check", f, "--prob", query, "--json"])
                v = json.loads(out)["value"]
                rows.append((name, f"[{v[0]:.7f}, {v[1]:.7f}]", wall, user, rss))
            for method, name in [("sound", "stormpy M.drn (sound env)"), ("svi", "stormpy M.drn (sound VI)")]:
                cmd = [sys.executable, __file__, "storm-check-drn", drn, "--method", method, "--query", query]
                out, wall, rss, user = timed(cmd)
                s = json.loads(out)
                rows.append((name, f"{s['value']:.9f}", wall, user, rss,
                             f"(load {s['load_seconds']:.2f} s, check {s['check_seconds']:.2f} s)"))
        print(f"load after:  {load()}")
    print(f"model: {args.states} states, {args.transitions} transitions, seed {args.seed}; "
          f"M.drn {sizes[drn]:.0f} MB, M.json {sizes[js]:.0f} MB; query {query}")
    print(f"{'run':28} {'Pmax(F goal)':>26} {'wall s':>7} {'user s':>7} {'max RSS MB':>10}")
    for r in rows:
        extra = r[5] if len(r) > 5 else ""
        print(f"{r[0]:28} {r[1]:>26} {r[2]:7.2f} {r[3]:7.2f} {r[4]:10.0f}  {extra}")


def scale(args):
    common = ["--states", str(args.states), "--transitions", str(args.transitions), "--seed", str(args.seed)]
    out, wall, rss, user = timed([args.enap, "bench", "prob", "--json"] + common)
    enap = json.loads(out)
    with tempfile.TemporaryDirectory() as d:
        prefix = os.path.join(d, "mdp")
        subprocess.run([args.enap, "bench", "prob", "--export-explicit", prefix] + common, check=True,
                       capture_output=True)
        rows = []
        for sound in [False, True]:
            cmd = [sys.executable, __file__, "storm-check", prefix + ".tra", prefix + ".lab"]
            if sound:
                cmd.append("--sound")
            sout, swall, srss, suser = timed(cmd)
            rows.append((sound, json.loads(sout), swall, srss, suser))
    print(f"model: {enap['states']} states, {enap['transitions']} transitions, seed {args.seed}")
    print(f"{'tool':34} {'Pmax(F goal)':>26} {'check s':>8} {'total s':>8} {'user s':>7} {'max RSS MB':>10}")
    print(f"{'enap (interval iteration, sound)':34} {'[%.7f, %.7f]' % (enap['lower'], enap['upper']):>26} "
          f"{enap['check_seconds']:8.2f} {wall:8.2f} {user:7.2f} {rss:10.0f}")
    for sound, s, swall, srss, suser in rows:
        name = "storm (stormpy sound env)" if sound else "storm (default VI, not sound)"
        print(f"{name:34} {s['value']:26.9f} {s['check_seconds']:8.2f} {swall:8.2f} {suser:7.2f} {srss:10.0f}"
              f"   (load {s['load_seconds']:.2f} s)")
    lo, hi = enap["lower"], enap["upper"]
    for sound, s, *_ in rows:
        v = s["value"]
        inside = lo - 1e-6 <= v <= hi + 1e-6
        print(f"storm {'sound' if sound else 'default'} value {'within' if inside else 'OUTSIDE'} 1e-6 of enap's interval")


def differential(args):
    import stormpy

    with tempfile.TemporaryDirectory() as d:
        subprocess.run([args.enap, "bench", "prob", "--differential", d, "--count", str(args.count),
                        "--seed", str(args.seed), "--steps", str(args.steps)], check=True, capture_output=True)
        cases = json.load(open(os.path.join(d, "enap.json")))["cases"]
        agree = disagree = 0
        worst = 0.0
        for case in cases:
            program = stormpy.parse_prism_program(os.path.join(d, case["file"]))
            model = stormpy.build_model(program)
            for r in case["results"]:
                prop = stormpy.parse_properties(r["query"], program)[0]
                env = stormpy.environments.sound()
                solver = env.solver() if callable(env.solver) else env.solver
                minmax = solver.min_max() if callable(solver.min_max) else solver.min_max
                minmax.precision = stormpy.Rational("1/1000000000")
                res = stormpy.model_checking(model, prop, only_initial_states=True, environment=env)
                v = res.get_value(model.initial_states[0])
                mid = 0.5 * (r["lower"] + r["upper"])
                err = max(abs(v - mid), 0.0)
                worst = max(worst, err)
                if r["lower"] - 1e-6 <= v <= r["upper"] + 1e-6:
                    agree += 1
                else:
                    disagree += 1
                    print(f"DISAGREE {case['file']} {r['query']}: enap [{r['lower']}, {r['upper']}] storm {v}")
        print(f"differential: {len(cases)} random PMMs, {agree + disagree} queries "
              f"(Pmax/Pmin F and F<={args.steps}): {agree} agree within 1e-6, {disagree} disagree; "
              f"largest |storm - enap midpoint| = {worst:.2e}")
        if disagree:
            sys.exit(1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="mode", required=True)
    s = sub.add_parser("scale")
    s.add_argument("--enap", default="target/release/enap")
    s.add_argument("--states", type=int, default=1_000_000)
    s.add_argument("--transitions", type=int, default=6_000_000)
    s.add_argument("--seed", type=int, default=1)
    d = sub.add_parser("differential")
    d.add_argument("--enap", default="target/release/enap")
    d.add_argument("--count", type=int, default=50)
    d.add_argument("--seed", type=int, default=1)
    d.add_argument("--steps", type=int, default=5)
    f = sub.add_parser("files")
    f.add_argument("--enap", default="target/release/enap")
    f.add_argument("--states", type=int, default=1_000_000)
    f.add_argument("--transitions", type=int, default=6_000_000)
    f.add_argument("--seed", type=int, default=1)
    f.add_argument("--repeat", type=int, default=1, help="runs of each side, alternating")
    f.add_argument("--dir", default=None, help="where the model files are written (a temporary directory in it)")
    r = sub.add_parser("storm-check-drn")
    r.add_argument("drn")
    r.add_argument("--query", default='Pmax=? [F "goal"]')
    r.add_argument("--method", choices=["sound", "svi"], default="sound")
    c = sub.add_parser("storm-check")
    c.add_argument("tra")
    c.add_argument("lab")
    c.add_argument("--query", default='Pmax=? [F "goal"]')
    c.add_argument("--sound", action="store_true")
    args = ap.parse_args()
    modes = {"scale": scale, "files": files, "differential": differential, "storm-check": storm_check,
             "storm-check-drn": storm_check_drn}
    modes[args.mode](args)


if __name__ == "__main__":
    main()
