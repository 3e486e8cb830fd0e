"""What the docstrings and the README promise a user (issue: packaging and everyday use):
the Master's example runs, controllers are named after their functions, a controller may
measure calculated parameters, every exception the README lists lives where it says."""

from __future__ import annotations

import doctest
import importlib
import re
from pathlib import Path

import pytest

import spintether_fmu.cosim.master
from spintether_fmu.controllers.baselines import ConstantCommand
from spintether_fmu.cosim.master import Master
from fmu_cases import fmu_file

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.long
def test_the_master_docstring_example_runs():
    """The Examples section of Master (a callable controller on the two-bar FMU) runs as a
    doctest and prints what it says."""
    finder = doctest.DocTestFinder()
    tests = [t for t in finder.find(spintether_fmu.cosim.master) if t.examples]
    assert [t.name for t in tests] == ["spintether_fmu.cosim.master.Master"]
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in tests:
        runner.run(test)
    assert runner.failures == 0 and runner.tries >= 5


def test_controllers_are_named_after_their_function_or_class():
    """A function controller is named by its __name__, an object by its class, a lambda
    'controller'; a taken name gets _2."""
    harmonic = fmu_file("test:harmonic")

    def damper(t, y):
        return {"u": -y["v"]}

    with Master() as m:
        m.add_fmu("osc", harmonic)
        m.add_controller(damper, ["osc.v"], ["osc.u"], period=0.1)
        m.add_controller(lambda t, y: {}, ["osc.x"], [], period=0.1)
        m.add_controller(lambda t, y: {}, ["osc.x"], [], period=0.1)
        m.add_controller(ConstantCommand({}, period=0.5), [], [])
        result = m.run(stop_time=1.0)
    assert list(result.controllers) == ["damper", "controller", "controller_2",
                                        "ConstantCommand"]


def test_a_controller_measures_a_calculated_parameter():
    """SpinningTether's calculated parameter eps_per_ampere (0.333 per A for the default
    100/20/10 kg tether) reaches a controller at every sample, the value the FMU
    reports after initialization."""
    seen = []

    def watch(t, y):
        seen.append(y["eps"])
        return {}

    with Master() as m:
        m.add_fmu("t", "SpinningTether", kind="CoSimulation")
        m.add_controller(watch, {"eps": "t.eps_per_ampere"}, [], period=0.5)
        m.run(stop_time=2.0, outputs=["t.spin_rate"])
        reported = float(m.nodes["t"].inst.get("eps_per_ampere"))
    assert len(seen) == 5 and len(set(seen)) == 1
    assert seen[0] == pytest.approx(0.333, abs=5e-4)
    assert seen[0] == reported


def test_every_exception_the_readme_lists_lives_where_it_says():
    """The README's table of exceptions: each `module.Name` imports and is an exception."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Errors"):]
    section = section[: section.find("\n## ", 1)]
    listed = re.findall(r"`(spintether_fmu[\w.]*)\.(\w+(?:Error|Exception))`", section)
    assert len(listed) >= 7
    for module, name in listed:
        cls = getattr(importlib.import_module(module), name)
        assert isinstance(cls, type) and issubclass(cls, Exception), (module, name)


def readme_block(language: str, containing: str) -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = [b for b in re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)
              if containing in b]
    assert len(blocks) == 1, containing
    return blocks[0]


@pytest.mark.long
def test_the_readmes_pytest_example_passes_with_the_plugin(pytester):
    """The README's controller-in-the-loop test, saved as a user's test file, passes
    under pytest with nothing but the installed plugin (no conftest)."""
    pytester.makepyfile(test_readme=readme_block("python", "def test_"))
    run = pytester.runpytest_subprocess("-p", "no:randomly", "-p", "no:cacheprovider")
    run.assert_outcomes(passed=1)
