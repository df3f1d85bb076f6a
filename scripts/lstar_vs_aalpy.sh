#!/usr/bin/env bash
# Runs `enap learn active --algorithm lstar` on every model of the AALpy reference CSV, under
# the perfect oracle and the default oracle (seed 0), and prints one CSV row per model next
# to AALpy 2.0.0's figures (L* with Rivest–Schapire; perfect and wp_n+1).
# Usage: scripts/lstar_vs_aalpy.sh [path/to/enap]   (default: target/release/enap)
set -euo pipefail
ENAP=${1:-target/release/enap}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
CSV=$ROOT/benches/reference/aalpy_mealy_bench.csv
BENCH=$ROOT/examples/models/aalpy
TMP=$(mktemp -d)
echo "model,type,states,mq_perfect,aalpy_mq_perfect,eq_tests_default,eq_symbols_default,aalpy_eq_tests_wp_n+1,aalpy_eq_steps_wp_n+1,equivalent_default"
python3 - "$CSV" <<'PY' > "$TMP/models"
import csv, sys
seen = {}
for r in csv.DictReader(open(sys.argv[1])):
    if r["algorithm"] != "lstar_rs":
        continue
    seen.setdefault(r["model"], {"type": r["automaton_type"]})[r["eq_oracle"]] = r
for m, v in seen.items():
    p, w = v["perfect"], v["wp_n+1"]
    print(m, v["type"], p["mq_learning"], w["eq_oracle_tests"], w["eq_oracle_steps"])
PY
while read -r model type mq_ref tests_ref steps_ref; do
  "$ENAP" learn active --target "$BENCH/$model" --type "$type" --algorithm lstar --oracle perfect \
    --stats "$TMP/p.json" --out "$TMP/p.dot" > /dev/null
  "$ENAP" learn active --target "$BENCH/$model" --type "$type" --algorithm lstar --seed 0 \
    --stats "$TMP/d.json" --out "$TMP/d.dot" > /dev/null
  python3 - "$TMP/p.json" "$TMP/d.json" "$model" "$type" "$mq_ref" "$tests_ref" "$steps_ref" <<'PY'
import json, sys
p, d = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
m, t, mq, tests, steps = sys.argv[3:8]
print(f"{m},{t},{p['states']},{p['membership_queries']},{mq},{d['eq_oracle_queries']},{d['eq_oracle_symbols']},{tests},{steps},{d['equivalent_to_target']}")
PY
done < "$TMP/models"
rm -rf "$TMP"
