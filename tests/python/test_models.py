"""`enap.load`, `Model` and checking from Python."""

import json

import numpy as np
import pytest

import enap


def test_load_save_round_trip_and_equivalence(root, tmp_path):
    model = enap.load(root / "examples/models/tcp_linux_client.dot")
    assert (model.kind, model.size, len(model.inputs)) == ("mealy", 15, 10)
    assert model.states[0] == "s0"
    model.save(tmp_path / "m.json")
    again = enap.load(tmp_path / "m.json")
    assert again.equivalent(model)
    assert again.to_json() == model.to_json()
    # One output changed: not equivalent.
    changed = json.loads(model.to_json())
    changed["transitions"][-1]["output"] = changed["outputs"][0] if changed["transitions"][-1]["output"] != changed["outputs"][0] else changed["outputs"][1]
    (tmp_path / "changed.json").write_text(json.dumps(changed))
    assert not enap.load(tmp_path / "changed.json").equivalent(model)
    # Other alphabets cannot be compared (as `enap equiv` says).
    other = enap.load(root / "examples/models/aalpy/SimpleABC/simple_abc_mealy.dot")
    with pytest.raises(enap.EnapError, match="the input alphabets differ"):
        other.equivalent(model)


def test_bad_files_raise_enap_error_with_the_cli_message(tmp_path):
    bad = tmp_path / "bad.dot"
    bad.write_text("digraph g { s0 -> }\n")
    with pytest.raises(enap.EnapError, match="bad.dot"):
        enap.load(bad)
    with pytest.raises(enap.EnapError):
        enap.load(tmp_path / "missing.json")


def test_run_names_unknown_inputs(root):
    model = enap.load(root / "examples/models/tcp_linux_client.dot")
    with pytest.raises(enap.EnapError, match="unknown input 'nope' at position 1"):
        model.run(["CONNECT", "nope"])


def test_checking_returns_result_objects(root):
    pmm = enap.load(root / "examples/models/frozenlake.json")
    reach = pmm.check("Pmax=? [ F in = c15 ]")
    assert reach.verdict == "value" and reach.holds is None
    assert reach.value == pytest.approx((1.0, 1.0), abs=1e-9)

    results = pmm.check_spec(root / "specs/frozenlake.spec")
    assert [(r.name, r.verdict) for r in results] == [
        ("no_crossing", "holds"),
        ("goal_after_c14", "holds"),
        ("reach_goal", "value"),
        ("never_right", "violated"),
    ]
    cex = results[-1].counterexample
    # The counterexample steps name the demonstrations behind each edge (tau2 goes right at c9).
    assert cex["steps"][-1]["input"] == "c10"
    assert {"episode": 1, "step": 4, "id": "tau2"} in cex["steps"][-1]["evidence"]
    assert not results[-1] and bool(results[0])

    with pytest.raises(enap.EnapError, match="unknown input `c99`"):
        pmm.check_ltlf("G !(in = c99)")


def test_the_controller_replays_a_demonstration(root):
    pmm = enap.load(root / "examples/models/frozenlake.json")
    episodes = [json.loads(line) for line in open(root / "examples/data/frozenlake.jsonl")]
    for episode in episodes:
        ctl = enap.Controller(pmm)
        for step in episode["steps"]:
            a = ctl.act(step["input"])
            assert isinstance(a, np.ndarray) and a.dtype == np.float64
            # a_base is the demonstrations' mean action: at the decision point c9 one
            # episode went down and the other right, elsewhere they agree.
            expected = [0, 0.5, 0.5, 0] if step["input"] == "c9" else step["action"]
            np.testing.assert_allclose(a, expected, atol=1e-12)
        assert ctl.fallbacks == 0
    ctl.reset()
    assert ctl.state == pmm.states[0]
    with pytest.raises(TypeError, match="runs a PMM"):
        enap.Controller(enap.load(root / "examples/models/tcp_linux_client.dot"))
