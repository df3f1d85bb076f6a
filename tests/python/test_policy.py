"""`enap.Policy`: saved BC and ENAP policy files acting from Python."""

import numpy as np
import pytest

import enap


@pytest.fixture
def demos(enap_cli, tmp_path):
    out = tmp_path / "demos.jsonl"
    run = enap_cli("sim", "record", "--task", "peg-insert", "--episodes", "6", "--seed", "1", "--out", out)
    assert run.returncode == 0, run.stderr
    return out


def test_saved_policies_act_like_in_enap_eval(enap_cli, demos, tmp_path):
    bc, ens = tmp_path / "bc.json", tmp_path / "enap.json"
    for args, path in [(["train", "bc", "--epochs", "2"], bc), (["train", "enap", "--epochs", "2", "--hidden", "8"], ens)]:
        run = enap_cli(*args, "--data", demos, "--seed", "1", "--out", path)
        assert run.returncode == 0, run.stderr
    data = enap.load_dataset(demos)
    features = data["features"]
    for path, name in [(bc, "bc-mlp"), (ens, "enap")]:
        policy = enap.Policy.load(path)
        assert policy.name == name
        assert (policy.observation_dim, policy.action_dim) == (features.shape[1], data["actions"].shape[1])
        first = [policy.act(features[t]) for t in range(5)]
        assert all(a.dtype == np.float64 and a.shape == (4,) and np.isfinite(a).all() for a in first)
        # Same episode after reset: the same actions (the policies are deterministic).
        policy.reset()
        np.testing.assert_array_equal(np.array([policy.act(features[t]) for t in range(5)]), np.array(first))
        with pytest.raises(enap.EnapError, match=f"takes {features.shape[1]}-d observations, got 3"):
            policy.act(np.zeros(3))


def test_a_file_that_is_not_a_policy_is_refused(root):
    with pytest.raises(enap.EnapError, match="no \"format\" field|not a policy format"):
        enap.Policy.load(root / "examples/models/frozenlake.json")
