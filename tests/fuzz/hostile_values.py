"""Hostile values for fuzzing the public Python and command-line entries, a time bound
for each call, and the oracle: a documented error naming the bad input, or success.

Used by tests/test_fuzz_public_api.py; ``SPINTETHER_FUZZ_EXAMPLES`` scales the number of
examples (scripts/fuzz_long.py --api sets it high).
"""

from __future__ import annotations

import math
import os
import signal
from contextlib import contextmanager

import numpy as np
from hypothesis import strategies as st

#: examples per fuzzed entry in the default suite (seconds in all) and in long runs
EXAMPLES = int(os.environ.get("SPINTETHER_FUZZ_EXAMPLES", "0")) or None


def examples(default: int) -> int:
    """Examples of one fuzz test: ``default`` unless SPINTETHER_FUZZ_EXAMPLES is set."""
    return EXAMPLES or default


class _Opaque:
    def __repr__(self) -> str:
        return "<opaque object>"


#: wrong types, NaN/Inf, huge/negative/zero values, empty strings, numpy oddities
SPECIAL = [None, "", " ", "abc", "1.0", "nan", "50 deg", True, False, [], {}, [1.0, 2.0],
           {"a": 1.0}, (), b"x", _Opaque(), math.nan, math.inf, -math.inf, 0, 0.0, -0.0, -1,
           -1.0, 1e-320, -1e300, 1e300, 1.7976931348623157e308, 10**400, -(10**400), 2**63,
           np.float64(np.nan), np.float64(np.inf), np.int64(-1), np.int64(0), np.float32(0.5),
           np.array([1.0, 2.0]), np.array(np.nan), np.array(0.5), np.bool_(True)]

hostile = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True),
                    st.integers(min_value=-(10**30), max_value=10**30), st.text(max_size=8))

#: strings for command-line values
CLI_SPECIAL = ["", " ", "-1", "0", "1", "2", "0.5", "nan", "inf", "-inf", "1e999", "1e-320",
               "99999999999999999999", "abc", "45deg", "45DEG", "45 rad", "=", ":", "a=b",
               "eps1=0:1:2", "eps1=0:1:0", "eps1=nan:1:2", "inclination=30deg",
               "inclination=", "=1", "nosuch=1", "x=1:2:3", "TwoBarTether", "OneBarTether",
               "Nope", "frequencies", "--", "é", "1,2"]

cli_value = st.one_of(st.sampled_from(CLI_SPECIAL), st.text(max_size=6))


class Hang(AssertionError):
    """A fuzzed call did not return within its time bound."""


@contextmanager
def bounded(seconds: float, what: str):
    """Fail with :class:`Hang` if the block takes longer than ``seconds`` (SIGALRM: main
    thread only)."""
    def on_alarm(signum, frame):
        raise Hang(f"{what}: no answer within {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def check_call(call, allowed: tuple[type[BaseException], ...], names: tuple[str, ...],
               seconds: float = 30.0, what: str = "call"):
    """Run ``call()`` within ``seconds``: it returns (the value), or raises one of
    ``allowed`` whose message contains one of ``names`` (the bad input). Anything else
    fails the test with what happened."""
    try:
        with bounded(seconds, what):
            return call()
    except Hang:
        raise
    except allowed as exc:
        text = str(exc)
        assert any(n in text for n in names), f"{what}: {type(exc).__name__}({text!r}) " \
                                              f"does not name {names}"
        return exc
