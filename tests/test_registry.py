"""The registry's declaration cache re-reads a model when any file of its declaration
changed: variables.toml, an included shared fragment, or the constants."""

from __future__ import annotations

import os
import shutil
import time

import spintether_fmu
from spintether_fmu import registry


def test_a_changed_shared_fragment_is_seen_by_the_registry(tmp_path, monkeypatch):
    """Edit the description of a variable in fmu_src/shared/spinning/ (a fragment both
    spinning models include): describe() reports the new text for both models."""
    src = tmp_path / "fmu_src"
    shutil.copytree(spintether_fmu.source_root(), src, symlinks=True)
    monkeypatch.setattr(registry, "source_root", lambda: src)
    before = {m: registry._declarations()[m] for m in ("SpinningTether", "SpinPlaneAveraged")}
    fragment = next((src / "shared" / "spinning").glob("*.toml"))
    name = next(v.name for v in before["SpinningTether"].variables
                if v.description and v.description in fragment.read_text())
    old = next(v.description for v in before["SpinningTether"].variables if v.name == name)
    fragment.write_text(fragment.read_text().replace(old, old + " (edited)"))
    later = time.time_ns() + 10**9
    os.utime(fragment, ns=(later, later))
    for model in before:
        decl = registry._declarations()[model]
        assert next(v.description for v in decl.variables if v.name == name) == \
            old + " (edited)", model
