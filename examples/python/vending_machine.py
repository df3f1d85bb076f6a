"""Learn a Python system with enap's L#, check it with LTL, and draw it.

The system is a vending machine written as an AALpy `SUL` class would be: `pre()` resets it,
`step(input)` returns what it answers, `post()` cleans up. An AALpy user's own class works
unchanged (it may inherit from `aalpy.base.SUL`). Run: `python examples/python/vending_machine.py`.
"""

import os
import shutil
import subprocess
import sys
import tempfile

import enap

PRICE = 15
MAX_CREDIT = 20


class VendingMachine:
    """Takes 5 and 10 cent coins up to 20 cents; a soda costs 15."""

    def __init__(self):
        self.credit = 0

    def pre(self):
        self.credit = 0

    def post(self):
        pass

    def step(self, letter):
        if letter == "button":
            if self.credit >= PRICE:
                self.credit -= PRICE
                return "soda"
            return "need_more"
        value = {"coin5": 5, "coin10": 10}[letter]
        if self.credit + value > MAX_CREDIT:
            return "returned"
        self.credit += value
        return f"credit_{self.credit}"


def main():
    inputs = ["coin5", "coin10", "button"]
    model = enap.learn(VendingMachine(), inputs, algorithm="lsharp", seed=1)
    print(f"learned {model}: states {model.states}")
    print(f"{model.stats['sul_steps']} calls of step(), {model.stats['sul_resets']} resets")

    # One state per credit: 0, 5, 10, 15, 20 cents.
    assert model.size == 5, model.size
    assert model.run(["coin10", "coin5", "button", "button"]) == ["credit_10", "credit_15", "soda", "need_more"]
    assert model.run(["coin10", "coin10", "coin5"]) == ["credit_10", "credit_20", "returned"]

    # The machine is the one we wrote: compare it with its DOT picture, read back.
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "vending.dot")
        model.save(path)
        assert enap.load(path).equivalent(model)

        # A soda only comes out when the button is pressed: holds.
        only_button = model.check_ltl("G (out = soda -> in = button)")
        print(only_button)
        assert only_button.holds is True

        # "The button always gives a soda" is false: the counterexample is a run from the start.
        always_soda = model.check_ltl("G (in = button -> out = soda)")
        print(always_soda)
        assert always_soda.holds is False
        cex = always_soda.counterexample
        assert (cex["inputs"], cex["outputs"]) == (["button"], ["need_more"]), cex

        # Draw it when Graphviz is installed.
        if shutil.which("dot"):
            svg = os.path.join(tmp, "vending.svg")
            subprocess.run(["dot", "-Tsvg", path, "-o", svg], check=True)
            assert os.path.getsize(svg) > 0
            print("drew the machine with Graphviz")
    print("ok")


if __name__ == "__main__":
    sys.exit(main())
