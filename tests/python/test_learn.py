"""`enap.learn`: active learning of Python systems (AALpy's SUL protocol)."""

import json

import pytest
from conftest import DictMealy

import enap


class Turnstile:
    def pre(self):
        self.locked = True

    def step(self, letter):
        if letter == "coin":
            out = "unlock" if self.locked else "thanks"
            self.locked = False
        else:
            out = "blocked" if self.locked else "lock"
            self.locked = True
        return out


@pytest.mark.parametrize("algorithm", ["lsharp", "lstar", "kv"])
def test_a_python_system_gives_the_machine_and_queries_of_enap_learn_active(root, enap_cli, tmp_path, algorithm):
    target_path = root / "examples/models/tcp_linux_client.dot"
    target = enap.load(target_path)
    sul = DictMealy(json.loads(target.to_json()))
    learned = enap.learn(sul, target.inputs, algorithm=algorithm)
    assert learned.kind == "mealy"
    assert learned.size == target.size == 15
    assert learned.equivalent(target)

    stats_path = tmp_path / "stats.json"
    run = enap_cli("learn", "active", "--target", target_path, "--type", "mealy", "--algorithm", algorithm, "--stats", stats_path)
    assert run.returncode == 0, run.stderr
    cli = json.loads(stats_path.read_text())
    for key in ["states", "learning_rounds", "membership_queries", "membership_symbols", "equivalence_queries", "eq_oracle_queries", "eq_oracle_symbols"]:
        assert learned.stats[key] == cli[key], key
    # Every query that reached the system was one reset and its steps.
    assert learned.stats["sul_resets"] == sul.resets == cli["membership_queries"] + cli["eq_oracle_queries"]
    assert learned.stats["sul_steps"] == sul.steps == cli["membership_symbols"] + cli["eq_oracle_symbols"]


def test_symbols_may_be_any_hashable_values():
    class Counter:
        def pre(self):
            self.n = 0

        def step(self, letter):
            self.n = (self.n + letter[1]) % 3
            return self.n

    inputs = [("add", 1), ("add", 2)]
    model = enap.learn(Counter(), inputs, algorithm="lstar")
    assert model.size == 3
    assert model.inputs == inputs
    assert model.run([("add", 1), ("add", 1), ("add", 1), ("add", 2)]) == [1, 2, 0, 2]
    assert sorted(model.outputs) == [0, 1, 2]
    # DOT and JSON name symbols by str().
    assert "('add', 1)/1" in model.to_dot()


def test_dfa_and_moore_machines_ask_the_empty_word_with_step_none():
    class EvenAs:
        """Accepts words with an even number of a's; step(None) asks the initial state."""

        def pre(self):
            self.even = True

        def step(self, letter):
            if letter == "a":
                self.even = not self.even
            return self.even

    dfa = enap.learn(EvenAs(), ["a", "b"], kind="dfa")
    assert (dfa.kind, dfa.size) == ("dfa", 2)
    assert dfa.accepts([]) and dfa.accepts(["a", "b", "a"]) and not dfa.accepts(["a"])

    class Parity(EvenAs):
        def step(self, letter):
            return "even" if super().step(letter) else "odd"

    moore = enap.learn(Parity(), ["a", "b"], kind="moore", algorithm="kv")
    assert (moore.kind, moore.size) == ("moore", 2)
    assert moore.run(["a", "b", "a"]) == ["odd", "odd", "even"]


def test_an_exception_in_step_propagates_with_the_word_being_asked():
    class Broken(Turnstile):
        def step(self, letter):
            if letter == "push" and not self.locked:
                raise RuntimeError("jammed")
            return super().step(letter)

    with pytest.raises(RuntimeError, match="jammed") as info:
        enap.learn(Broken(), ["coin", "push"])
    # The note names the whole word asked; it fails on its last input, a push while unlocked.
    notes = getattr(info.value, "__notes__", [])
    assert len(notes) == 1 and notes[0].startswith("enap: raised by the system while asking the word ["), notes
    assert notes[0].endswith("'coin', 'push']"), notes


def test_nondeterminism_is_a_typed_error_with_both_answers():
    class Flaky(Turnstile):
        """After ten resets, its first coin says "surprise" instead of "unlock"."""

        resets = 0

        def pre(self):
            super().pre()
            Flaky.resets += 1

        def step(self, letter):
            out = super().step(letter)
            return "surprise" if Flaky.resets > 10 and out == "unlock" else out

    with pytest.raises(enap.NondeterminismError) as info:
        enap.learn(Flaky(), ["coin", "push"], algorithm="lstar")
    err = info.value
    assert isinstance(err, enap.EnapError)
    assert "not deterministic" in str(err)
    assert len(err.first) == len(err.second) == len(err.word) > 0
    assert "surprise" in err.first + err.second
    assert set(err.word) <= {"coin", "push"}


def test_bad_arguments_say_what_was_expected():
    with pytest.raises(ValueError, match="unknown kind"):
        enap.learn(Turnstile(), ["coin"], kind="nfa")
    with pytest.raises(ValueError, match="algorithm: "):
        enap.learn(Turnstile(), ["coin"], algorithm="dfs")
    with pytest.raises(ValueError, match="black box"):
        enap.learn(Turnstile(), ["coin"], oracle="perfect")
    with pytest.raises(ValueError, match="listed twice"):
        enap.learn(Turnstile(), ["coin", "coin"])
    with pytest.raises(ValueError, match="no `pre` method"):
        enap.learn(object(), ["coin"])


def test_an_aalpy_sul_subclass_works_unchanged():
    aalpy = pytest.importorskip("aalpy.base")

    class AalpyTurnstile(aalpy.SUL):
        def __init__(self):
            super().__init__()
            self.inner = Turnstile()

        def pre(self):
            self.inner.pre()

        def post(self):
            pass

        def step(self, letter):
            return self.inner.step(letter)

    model = enap.learn(AalpyTurnstile(), ["coin", "push"])
    assert model.size == 2
