"""`enap.learn_pmm` and `enap.symbolize` from NumPy arrays."""

import json

import numpy as np
import pytest

import enap


def frozenlake(root):
    episodes = [json.loads(line) for line in open(root / "examples/data/frozenlake.jsonl")]
    cells = [s["input"] for e in episodes for s in e["steps"]]
    actions = np.array([s["action"] for e in episodes for s in e["steps"]], dtype=float)
    index = np.repeat(np.arange(len(episodes)), [len(e["steps"]) for e in episodes])
    return episodes, cells, actions, index


def test_arrays_give_the_cli_model_byte_for_byte(root):
    episodes, cells, actions, index = frozenlake(root)
    # The command that made examples/models/frozenlake.json (see specs/frozenlake.spec).
    model = enap.learn_pmm(
        actions, inputs=cells, episode_index=index, episode_ids=[e["id"] for e in episodes],
        encoder="random-rnn", action_check="mean",
    )
    assert model.to_json() == (root / "examples/models/frozenlake.json").read_text()
    assert model.stats["states"] == model.size == 10
    assert model.stats["counterexamples"] == [["c0", "c4", "c8", "c9"]]


def test_the_paper_walkthrough_from_arrays(root):
    episodes = [json.loads(line) for line in open(root / "examples/data/frozenlake-paper.jsonl")]
    cells = [s["input"] for e in episodes for s in e["steps"]]
    actions = np.array([s["action"] for e in episodes for s in e["steps"]], dtype=np.float32)
    starts = np.cumsum([0] + [len(e["steps"]) for e in episodes[:-1]])
    model = enap.learn_pmm(actions, inputs=cells, episode_starts=starts, rules="paper", encoder="random-rnn", seed=13)
    # The appendix's four hypotheses: 2, 4, 6 and 8 states.
    assert model.stats["hypotheses"] == [2, 4, 6, 8]
    assert model.size == 8
    # The same reading switch by switch, as `enap learn pmm` names them: the same rounds.
    switches = dict(closedness="initial", support="similar", eq_order="first-episode", action_check="nearest",
                    cex_rows="dissimilar", nis="node", prune_rule="self-loop")
    one_by_one = enap.learn_pmm(actions, inputs=cells, episode_starts=starts, encoder="random-rnn", seed=13, **switches)
    assert one_by_one.stats["hypotheses"] == [2, 4, 6, 8]
    assert one_by_one.to_json() == model.to_json()
    with pytest.raises(ValueError, match="option prune_rule: unknown prune rule `loop`: expected nis, self-loop"):
        enap.learn_pmm(actions, inputs=cells, episode_starts=starts, prune_rule="loop")


def test_integer_ids_with_names_and_errors_name_the_place():
    actions = np.zeros((4, 2))
    model = enap.learn_pmm(actions, inputs=np.array([0, 1, 0, 1]), input_names=["a", "b"], episode_starts=[0, 2])
    assert sorted(model.inputs) == ["a", "b"]
    with pytest.raises(ValueError, match=r"inputs\[2\] = 7"):
        enap.learn_pmm(actions, inputs=np.array([0, 1, 7, 1]), input_names=["a", "b"], episode_starts=[0, 2])
    with pytest.raises(ValueError, match="episode_starts"):
        enap.learn_pmm(actions, inputs=["a", "b", "a", "b"], episode_starts=[1, 2])
    bad = actions.copy()
    bad[3, 1] = np.nan
    with pytest.raises(enap.EnapError, match=r"episode ep1, step 1: `action\[1\]` is NaN: expected a finite number"):
        enap.learn_pmm(bad, inputs=["a", "b", "a", "b"], episode_starts=[0, 2])
    with pytest.raises(TypeError, match='unknown option "tau": expected one of rules, tau_sim'):
        enap.learn_pmm(actions, inputs=["a", "b", "a", "b"], episode_starts=[0, 2], tau=0.5)
    with pytest.raises(enap.EnapError, match="say where episodes begin"):
        enap.learn_pmm(actions, inputs=["a", "b", "a", "b"])


def blobs(seed=0, per=60):
    rng = np.random.default_rng(seed)
    centres = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0]])
    points = np.concatenate([c + rng.normal(scale=0.3, size=(per, 3)) for c in centres])
    truth = np.repeat(np.arange(3), per)
    return points, truth


def same_partition(a, b):
    pairs = set(zip(a.tolist(), b.tolist()))
    return len(pairs) == len(set(a.tolist())) == len(set(b.tolist()))


def test_symbolize_finds_the_clusters_and_assigns_new_points():
    points, truth = blobs()
    symbols, symbolizer = enap.symbolize(points, min_cluster_size=10)
    assert symbols.dtype == np.int64 and symbols.shape == (180,)
    assert same_partition(symbols, truth)
    assert symbolizer.feature_dim == 3 and len(symbolizer.symbols) == 3
    first = symbolizer.symbols[symbols[0]]
    assert symbolizer.assign(np.array([0.1, -0.1, 0.0])) == first


def test_features_are_symbolized_and_the_controller_takes_them(tmp_path):
    points, truth = blobs(per=30)
    # Three-step episodes visiting the clusters in order, acting with the cluster number.
    order = np.concatenate([np.arange(i, 90, 30) for i in range(30)])
    features, phase = points[order], truth[order]
    actions = phase.astype(float).reshape(-1, 1)
    model = enap.learn_pmm(actions, features=features, episode_starts=np.arange(0, 90, 3), min_cluster_size=10)
    assert model.symbolizer is not None and len(model.symbolizer.symbols) == 3
    # A chain: the state before each of the three steps, and the one after the last.
    assert model.size == 4
    ctl = enap.Controller(model)
    for t in range(3):
        np.testing.assert_allclose(ctl.act(features[t]), [phase[t]])
    model.symbolizer.save(tmp_path / "s.json")
    again = enap.Symbolizer.load(tmp_path / "s.json")
    assert again.symbols == model.symbolizer.symbols


def test_a_dataset_file_loads_into_learn_pmm_arguments(root, tmp_path):
    data = enap.load_dataset(root / "examples/data/frozenlake.jsonl")
    assert sorted(data) == ["actions", "episode_ids", "episode_starts", "input_names", "inputs"]
    assert data["actions"].shape == (14, 4) and data["episode_ids"] == ["tau1", "tau2"]
    model = enap.learn_pmm(**data, encoder="random-rnn", action_check="mean")
    assert model.to_json() == (root / "examples/models/frozenlake.json").read_text()

    features = enap.load(root / "examples/data/pick-place-features.jsonl")
    assert "features" in features and "inputs" not in features
    model = enap.learn_pmm(**features, holdout=0.25, seed=0)
    assert model.symbolizer is not None
    assert model.stats["held_out_explained"] == model.stats["held_out_episodes"] > 0
    model.symbolizer.save(tmp_path / "s.json")
    assert isinstance(enap.load(tmp_path / "s.json"), enap.Symbolizer)
    with pytest.raises(enap.EnapError, match="missing.jsonl"):
        enap.load_dataset(tmp_path / "missing.jsonl")
