#!/usr/bin/env python3
"""Cross-check enap's PRISM export with Storm (stormpy).

Converts every MDP benchmark model to PRISM with `enap convert`, has Storm parse and build it,
checks that Storm builds exactly enap's states and branches (these models keep their outputs on
states, so the export has no output variable), and evaluates AALpy's evaluation
properties (`prism_eval_props/`) on the models they belong to.

Usage: pip install stormpy; cargo build; python3 scripts/check_prism_storm.py [BENCHMARKS_DIR]
Exit code 1 if any model fails to parse or build.
"""
import json
import os
import subprocess
import sys
import tempfile

import stormpy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENAP = os.path.join(ROOT, "target", "debug", "enap")
BENCH = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "examples", "models", "aalpy")

MODELS = {
    "MDPs/first_grid.dot": "first_eval.props",
    "MDPs/second_grid.dot": "second_eval.props",
    "MDPs/shared_coin.dot": "shared_coin_eval.props",
    "MDPs/slot_machine.dot": "slot_machine_eval.props",
    "MDPs/mqtt.dot": "emqtt_two_client.props",
    "MDPs/tcp.dot": "tcp_eval.props",
    "MDPs/bluetooth.dot": "bluetooth.props",
    "MDPs/faulty_car_alarm.dot": None,
    "Bluetooth/CC2640R2-no-feature-req_stochastic.dot": None,
}


def main():
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for rel, props_file in MODELS.items():
            dot = os.path.join(BENCH, rel)
            out = os.path.join(tmp, os.path.basename(rel) + ".prism")
            subprocess.run([ENAP, "convert", dot, "--to", "prism", "-o", out], check=True)
            info = json.loads(subprocess.run([ENAP, "info", dot, "--json"], check=True, capture_output=True).stdout)
            try:
                prog = stormpy.parse_prism_program(out)
                model = stormpy.build_model(prog)
            except Exception as e:  # noqa: BLE001 - report and continue
                print(f"FAIL {rel}: {e}")
                failed += 1
                continue
            print(f"{rel}: enap {info['states']} states, {info['transitions']} branches; "
                  f"Storm {model.nr_states} states, {model.nr_transitions} transitions")
            if (model.nr_states, model.nr_transitions) != (info["states"], info["transitions"]):
                print(f"FAIL {rel}: Storm's size differs from enap's")
                failed += 1
            if props_file:
                text = open(os.path.join(BENCH, "prism_eval_props", props_file)).read()
                for line in [l.strip() for l in text.splitlines() if l.strip()][:3]:
                    props = stormpy.parse_properties(line, prog)
                    built = stormpy.build_model(prog, props)
                    res = stormpy.model_checking(built, props[0])
                    print(f"    {line}  =  {res.get_value(built.initial_states[0]):.6f}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
