"""The lifetime of extracted FMUs (one owner, copies that never own, a cache that checks what
it hands out) and what is extracted: the defects behind the order-dependent failures
``Cannot find shared library …/binaries/linux64/<model>.so`` of the whole suite."""

from __future__ import annotations

import gc
import os
import pickle
import subprocess
import sys
import time
from pathlib import Path

import pytest

import spintether_fmu
from spintether_fmu import fmi
from spintether_fmu.fmi import ExtractedFMU, FMUArchiveError, FMUCache, open_fmu

MODEL = "OneBarTether"


def _runs(fmu: ExtractedFMU) -> bool:
    """The FMU loads and advances (its binary is there)."""
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize({"inclination": 0.5})
        inst.do_step(0.0, 0.1)
        return inst.get("theta") == inst.get("theta")


def test_a_dropped_pickled_copy_leaves_the_original_folder():
    """pickle.loads(pickle.dumps(fmu)) then del: the copy does not own the folder, so the
    original still runs (the reported reproduction of the flaky suite)."""
    original = ExtractedFMU(spintether_fmu.fmu_path(MODEL))
    copy = pickle.loads(pickle.dumps(original))
    assert copy.unzipdir == original.unzipdir
    assert original.owner and not copy.owner
    del copy
    gc.collect()
    assert original.intact() and _runs(original)
    original.close()
    assert not original.unzipdir.exists()


def test_a_copy_whose_folder_is_gone_extracts_its_own(tmp_path):
    """On another machine (the folder does not exist) a copy re-extracts the archive into
    a folder of its own, which it owns."""
    original = ExtractedFMU(spintether_fmu.fmu_path(MODEL))
    data = pickle.dumps(original)
    original.close()
    copy = pickle.loads(data)
    assert copy.owner and copy.unzipdir != original.unzipdir and _runs(copy)
    folder = copy.unzipdir
    del copy
    gc.collect()
    assert not folder.exists()


def test_a_folder_given_relative_to_the_working_folder_runs(tmp_path, monkeypatch):
    """ExtractedFMU("folder") relative to the working folder instantiates: FMPy makes the
    resource location URI of the folder, which must be absolute. The FMU build traces its
    dependencies that way, so `spintether build --out fmus` failed (the wheel walk of
    issue 15)."""
    import zipfile

    with zipfile.ZipFile(spintether_fmu.fmu_path(MODEL)) as zf:
        zf.extractall(tmp_path / "extracted")
    monkeypatch.chdir(tmp_path)
    fmu = ExtractedFMU("extracted")
    assert fmu.unzipdir == tmp_path / "extracted" and _runs(fmu)


def test_the_owner_deletes_its_folder_when_collected_not_before():
    """weakref.finalize: the folder is removed when the owner is garbage-collected, and not
    while an instance of it is alive (the instance holds the FMU)."""
    fmu = ExtractedFMU(spintether_fmu.fmu_path(MODEL))
    folder = fmu.unzipdir
    inst = fmu.instantiate("ModelExchange")
    del fmu
    gc.collect()
    assert folder.is_dir()
    inst.free()
    del inst
    gc.collect()
    assert not folder.exists()


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_child_that_drops_the_owner_leaves_the_parents_folder():
    """A worker process forked from the parent inherits the owner object; dropping it in
    the child must not delete the parent's folder (only the extracting process deletes)."""
    fmu = ExtractedFMU(spintether_fmu.fmu_path(MODEL))
    pid = os.fork()
    if pid == 0:                                     # the child
        try:
            fmu.close()
            gc.collect()
        finally:
            os._exit(0)
    os.waitpid(pid, 0)
    assert fmu.intact() and _runs(fmu)


def test_the_cache_hands_out_only_what_is_still_valid(tmp_path):
    """FMUCache: the same object while valid; a new extraction after the archive changed
    (a rebuild) or after its folder was damaged."""
    cache = FMUCache()
    source = spintether_fmu.fmu_path(MODEL)
    archive = tmp_path / f"{MODEL}.fmu"
    archive.write_bytes(source.read_bytes())
    first = cache.get(archive)
    assert cache.get(archive) is first and cache.get(str(archive)) is first
    time.sleep(0.01)
    archive.write_bytes(source.read_bytes())          # "rebuilt": a new modification time
    os.utime(archive, ns=(time.time_ns(), time.time_ns()))
    second = cache.get(archive)
    assert second is not first and _runs(second)
    binary = next((second.unzipdir / "binaries").rglob("*.so"))
    binary.unlink()                                   # a damaged folder
    third = cache.get(archive)
    assert third is not second and third.intact() and _runs(third)
    assert cache.get(third) is third


def test_the_one_loader_takes_identifiers_paths_and_extracted_fmus():
    """open_fmu: a model identifier (built on demand), an .fmu path, an ExtractedFMU; an
    unknown name is a FileNotFoundError listing our models."""
    by_name = open_fmu(MODEL)
    assert open_fmu(MODEL) is by_name
    assert open_fmu(spintether_fmu.fmu_path(MODEL)) is by_name
    assert open_fmu(by_name) is by_name
    with pytest.raises(FileNotFoundError, match="TwoBarTether"):
        open_fmu("NoSuchModel")
    with pytest.raises(FileNotFoundError, match="no FMU at"):
        open_fmu("missing/NoSuchModel.fmu")


def test_only_what_an_importer_needs_is_extracted():
    """modelDescription.xml and this platform's binary are extracted; the sources and the
    documentation stay in the archive."""
    fmu = ExtractedFMU(spintether_fmu.fmu_path(MODEL))
    names = {p.relative_to(fmu.unzipdir).as_posix() for p in fmu.unzipdir.rglob("*")
             if p.is_file()}
    assert "modelDescription.xml" in names
    assert f"binaries/{fmi._PLATFORM}/{MODEL}{fmi._SHARED_LIB}" in names
    assert not any(n.startswith(("sources/", "documentation/")) for n in names), names


def test_the_extraction_limit_is_configurable(monkeypatch):
    """SPINTETHER_MAX_FMU_BYTES lowers the limit (the message names it); a value that is
    not a positive whole number is refused naming the variable."""
    path = spintether_fmu.fmu_path(MODEL)
    monkeypatch.setenv("SPINTETHER_MAX_FMU_BYTES", "1000")
    with pytest.raises(FMUArchiveError, match="SPINTETHER_MAX_FMU_BYTES"):
        ExtractedFMU(path)
    for bad in ("lots", "0", "-5"):
        monkeypatch.setenv("SPINTETHER_MAX_FMU_BYTES", bad)
        with pytest.raises(FMUArchiveError, match=f"SPINTETHER_MAX_FMU_BYTES = '{bad}'"):
            ExtractedFMU(path)
    assert fmi.MAX_UNPACKED_BYTES <= 256 * 2**20


def test_a_missing_fmu_path_prints_no_traceback(tmp_path):
    """FileNotFoundError, and nothing on stderr from a half-made object (the old __del__
    printed 'Exception ignored in ...')."""
    code = ("from spintether_fmu.fmi import ExtractedFMU\n"
            "try:\n    ExtractedFMU('nowhere/x.fmu')\nexcept FileNotFoundError as e:\n"
            "    print('refused:', e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0 and "refused: no FMU at nowhere/x.fmu" in out.stdout
    assert out.stderr == ""
