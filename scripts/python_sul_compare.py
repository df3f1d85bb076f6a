#!/usr/bin/env python3
"""enap.learn against AALpy 2.0.0 on the same Python SUL class, side by side in one run.

Both learners drive the same kind of Python object (an `aalpy.base.SUL` subclass walking a
benchmark Mealy machine's transition dict), so both pay Python's `step` cost; the table gives
the calls of `step` and `pre` that reached the system and the wall time, for L#, L* and KV.
Each tool uses an equivalence oracle that learns every model here exactly: enap its default
(random Wp tests, then the Wp-method with 1-2 extra states within a test budget), AALpy the
Wp-method with `max_number_of_states` = target states + 1 (AALpy's bound counts total states, so
early, small hypotheses are tested deeper). The oracles differ; the learners' own queries are
in the `enap learn active --stats` figures of the book.

    pip install . aalpy==2.0.0
    python3 scripts/python_sul_compare.py [--repeat 3] [--json]
"""

import argparse
import json
import sys
import time
from pathlib import Path

from aalpy.base import SUL
from aalpy.learning_algs import run_KV, run_Lsharp, run_Lstar
from aalpy.oracles import WpMethodEqOracle

import enap

ROOT = Path(__file__).resolve().parents[1]
MODELS = [
    "examples/models/tcp_linux_client.dot",
    "examples/models/aalpy/TCP/tcp_server_windows_trans.dot",
    "examples/models/aalpy/TLS/OpenSSL_1.0.2_server_regular.dot",
    "examples/models/aalpy/TCP/tcp_server_ubuntu_trans.dot",
]


class DictMealySUL(SUL):
    """A Mealy machine behind AALpy's SUL protocol (pre / step / post)."""

    def __init__(self, model_json):
        super().__init__()
        self.initial = model_json["initial"]
        self.delta = {(t["from"], t["input"]): (t["output"], t["to"]) for t in model_json["transitions"]}
        self.state = self.initial
        self.steps = 0
        self.resets = 0

    def pre(self):
        self.state = self.initial
        self.resets += 1

    def post(self):
        pass

    def step(self, letter):
        self.steps += 1
        out, self.state = self.delta[(self.state, letter)]
        return out


def run_enap(model, algorithm):
    sul = DictMealySUL(json.loads(model.to_json()))
    t0 = time.perf_counter()
    learned = enap.learn(sul, model.inputs, algorithm=algorithm)
    seconds = time.perf_counter() - t0
    assert learned.equivalent(model), "enap did not learn the model"
    return learned.size, sul.steps, sul.resets, seconds


def run_aalpy(model, algorithm):
    sul = DictMealySUL(json.loads(model.to_json()))
    oracle = WpMethodEqOracle(list(model.inputs), sul, max_number_of_states=model.size + 1)
    learn = {"lsharp": run_Lsharp, "lstar": run_Lstar, "kv": run_KV}[algorithm]
    t0 = time.perf_counter()
    learned = learn(list(model.inputs), sul, oracle, automaton_type="mealy", print_level=0)
    seconds = time.perf_counter() - t0
    assert learned.size == model.size, "AALpy did not learn the model"
    return learned.size, sul.steps, sul.resets, seconds


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per cell; the fastest is reported")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = []
    for path in MODELS:
        model = enap.load(ROOT / path)
        for algorithm in ["lsharp", "lstar", "kv"]:
            for tool, run in [("enap", run_enap), ("aalpy", run_aalpy)]:
                results = [run(model, algorithm) for _ in range(args.repeat)]
                states, steps, resets, _ = results[0]
                rows.append({
                    "model": Path(path).name, "states": model.size, "algorithm": algorithm, "tool": tool,
                    "learned_states": states, "steps": steps, "resets": resets,
                    "seconds": min(r[3] for r in results),
                })
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{'model':40} {'n':>3} {'alg':7} {'tool':6} {'learned':>7} {'step() calls':>12} {'resets':>8} {'seconds':>9}")
    for r in rows:
        print(f"{r['model']:40} {r['states']:>3} {r['algorithm']:7} {r['tool']:6} {r['learned_states']:>7} "
              f"{r['steps']:>12} {r['resets']:>8} {r['seconds']:>9.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
