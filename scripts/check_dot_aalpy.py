#!/usr/bin/env python3
"""Check that AALpy's loader reads the DOT that enap writes.

For every benchmark model enap loads, writes it with `enap convert --to dot`, loads the result
with aalpy.utils.load_automaton_from_file (type from `enap info --json`; PMMs as `mdp`), checks
the state count, and, for deterministic models whose original file AALpy can also read, runs
300 seeded random words on both and compares the outputs (symbols compared after trimming
spaces: AALpy keeps the spaces around `/` in labels such as `a / b`, enap trims them).

Usage: pip install aalpy; cargo build; python3 scripts/check_dot_aalpy.py [BENCHMARKS_DIR]
Exit code 1 on any difference.
"""
import glob
import json
import os
import random
import subprocess
import sys
import tempfile
import warnings

from aalpy.utils import load_automaton_from_file

warnings.filterwarnings("ignore")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENAP = os.path.join(ROOT, "target", "debug", "enap")
BENCH = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "examples", "models", "aalpy")


def main():
    rng = random.Random(1)
    loaded = compared = failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for orig in sorted(glob.glob(os.path.join(BENCH, "**", "*.dot"), recursive=True)):
            rel = os.path.relpath(orig, BENCH)
            info = subprocess.run([ENAP, "info", "--json", orig], capture_output=True)
            if info.returncode != 0:
                continue  # enap refuses it (ONFSM, pushdown, inconsistent probabilities)
            info = json.loads(info.stdout)
            kind = "mdp" if info["type"] == "pmm" else info["type"]
            out = os.path.join(tmp, rel.replace("/", "__"))
            subprocess.run([ENAP, "convert", orig, "--to", "dot", "-o", out], check=True)
            b = load_automaton_from_file(out, automaton_type=kind)
            loaded += 1
            if len(b.states) != info["states"]:
                print(f"FAIL {rel}: AALpy sees {len(b.states)} states, enap {info['states']}")
                failed += 1
                continue
            if kind == "mdp":
                continue
            try:
                a = load_automaton_from_file(orig, automaton_type=kind)
            except Exception:  # noqa: BLE001 - AALpy cannot read e.g. HTML labels
                continue
            amap = {str(x).strip(): x for x in a.get_input_alphabet()}
            alphabet = b.get_input_alphabet()
            for _ in range(300):
                w = [rng.choice(alphabet) for _ in range(rng.randint(0, 12))]
                a.reset_to_initial()
                b.reset_to_initial()
                oa = [str(a.step(amap[str(x).strip()])).strip() for x in w]
                ob = [str(b.step(x)).strip() for x in w]
                if oa != ob:
                    print(f"FAIL {rel}: on {w} the original answers {oa}, enap's DOT {ob}")
                    failed += 1
                    break
            compared += 1
    print(f"AALpy loaded {loaded} files written by enap; behaviour compared on {compared}; failures: {failed}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
