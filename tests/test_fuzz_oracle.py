"""The fuzzer's oracle is independent of the FMI layer it tests (issue: Structure): its model
table (tests/fuzz/fuzz_model.h) is written by tests/fuzz/harness.py from the declaration,
the fuzzer is compiled without the FMU's config.h, and its accept/reject expectations
match what the FMU does at the edges of every declared range."""

from __future__ import annotations

import math
import re

import pytest

from spintether_fmu.fmi import ExtractedFMU, FMIError

from fmu_cases import ALL_FMUS, declaration, fmu_file
from fuzz.harness import FUZZER_SOURCE, oracle_header


def test_fuzzer_shares_no_table_or_check_with_the_layer():
    """fmi_fuzz.c includes neither config.h nor the layer's tables, and has no copy of the
    layer's range check (the flags, the floor-based multiple test)."""
    source = FUZZER_SOURCE.read_text()
    assert '#include "config.h"' not in source and "FMI_LAYER_TABLES" not in source
    assert "VAR_INFO" not in source and "VAR_MIN_EXCLUSIVE" not in source
    assert "floor(0.5 * x)" not in source and "value_in_range" not in source


def _oracle(case):
    """name -> (accept_lo, accept_hi, multiple, set_before_init) parsed from the header."""
    decl = declaration(case)
    header = oracle_header(decl, "{guid}")
    rows = re.findall(r'\{"([^"]+)", KIND_\w+, TYPE_\w+, ([^}]*)\},', header)
    table = {}
    for name, fields in rows:
        values = [float(f.replace("-HUGE_VAL", "-inf").replace("HUGE_VAL", "inf"))
                  for f in fields.split(", ")]
        table[name] = (values[3], values[4], values[5], bool(values[6]))
    assert len(table) == len(decl.variables)
    return table


def _accepted(lo, hi, multiple, x):
    return lo <= x <= hi and (multiple == 0.0 or math.fmod(x, multiple) == 0.0)


@pytest.mark.parametrize("case", ALL_FMUS)
def test_oracle_agrees_with_the_fmu_at_every_range_edge(case):
    """For every parameter: the bounds, the doubles just inside and outside them, NaN,
    +-Inf and (with a step) a value between two multiples are accepted by fmi2SetReal
    exactly when the oracle table says so."""
    decl = declaration(case)
    table = _oracle(case)
    inst = ExtractedFMU(fmu_file(case)).instantiate("CoSimulation")
    checked = 0
    for par in decl.by_kind("parameter"):
        lo, hi, multiple, settable = table[par.name]
        assert settable
        candidates = [math.nan, math.inf, -math.inf, par.start]
        for bound in (par.min, par.max):
            if bound is not None:
                candidates += [bound, math.nextafter(bound, -math.inf),
                               math.nextafter(bound, math.inf)]
        if multiple:
            candidates.append(par.start + 0.5 * multiple)
        for x in candidates:
            inst.reset()
            try:
                inst.set({par.name: x})
                accepted = True
            except FMIError:
                accepted = False
            assert accepted == _accepted(lo, hi, multiple, x), (par.name, x)
            checked += 1
    inst.free()
    assert checked >= 4 * len(decl.by_kind("parameter"))
