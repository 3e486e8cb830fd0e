"""Every public name of the packages has a numpy-style docstring (issue: documentation,
"a test fails when a public name lacks a docstring").

The public names are those the API reference documents
(:mod:`spintether_fmu.app.api_inventory`: each public module's ``__all__``, the methods
and properties of public classes). A docstring is deficient when it is missing, lacks a
``Parameters`` entry for a parameter of the signature, lacks ``Returns`` (``Yields``)
although the code returns (yields) a value, or skips an example without saying why.

The names deficient today are listed in ``tests/docstring_debt.txt``; the list may only
shrink: a deficient name not on it fails (document it), and a name on it that is no longer
deficient fails too (remove it from the list).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from spintether_fmu.app.api_inventory import docstring_problems, public_api

DEBT = Path(__file__).resolve().parent / "docstring_debt.txt"

#: walks and parses every docstring of the packages: out of the fast tier
pytestmark = pytest.mark.long


def _debt() -> list[str]:
    lines = DEBT.read_text(encoding="utf-8").splitlines()
    return [line.strip() for line in lines if line.strip() and not line.startswith("#")]


@pytest.fixture(scope="module")
def deficient() -> dict[str, list[str]]:
    return {e.name: problems for e in public_api() if (problems := docstring_problems(e))}


def test_debt_list_is_sorted_and_unique():
    """The list is one ``module.name`` per line, sorted, each once (so merges stay clean)."""
    names = _debt()
    assert names == sorted(set(names))


def test_no_public_name_lacks_a_docstring_beyond_the_debt_list(deficient):
    """A public name that is not on the debt list has a complete numpy docstring."""
    new = {name: p for name, p in deficient.items() if name not in set(_debt())}
    assert not new, "document these public names (numpy style):\n" + "\n".join(
        f"  {name}: {'; '.join(p)}" for name, p in sorted(new.items()))


def test_debt_list_only_shrinks(deficient):
    """Every name on the debt list still exists and is still deficient: a name that was
    documented (or removed) must leave the list."""
    paid = [name for name in _debt() if name not in deficient]
    assert not paid, (f"remove from {DEBT.name} (documented now, or no longer public):\n  "
                      + "\n  ".join(paid))


def test_the_checker_finds_what_it_should():
    """The checker itself: a missing docstring, an undocumented parameter, a missing
    Returns section and an unexplained skip are found; a complete docstring passes."""
    from spintether_fmu.app.api_inventory import PublicName

    def bare(x):
        return x

    def partial(x, y):
        """Something.

        Parameters
        ----------
        x : float
        """
        return x + y

    def skipped():
        """Something.

        Examples
        --------
        >>> skipped()   # doctest: +SKIP
        """

    def complete(x: float) -> float:
        """Twice ``x``.

        Parameters
        ----------
        x : float

        Returns
        -------
        float

        Examples
        --------
        >>> complete(2.0)   # needs nothing; a skip for the test  # doctest: +SKIP
        4.0
        """
        return 2 * x

    def check(f):
        return docstring_problems(PublicName(f"tests.{f.__name__}", f, "function",
                                             f"tests.{f.__name__}"))

    assert check(bare) == ["no docstring"]
    assert check(partial) == ["Parameters: y not documented", "no Returns section"]
    assert check(skipped) == ["an example is skipped (+SKIP) without a reason (a comment "
                              "before the directive)"]
    assert check(complete) == []
