"""What the new user's walk through the README on an installed wheel found in the command
line (issue 15's closing check): outputs refused before any work, and help that shows
commands which run outside a checkout."""

from __future__ import annotations

import pytest

from spintether_fmu.app.cli import main


def _never(*args, **kwargs):
    raise AssertionError("the command started its work before refusing the output")


@pytest.mark.parametrize("argv, option", [
    (["demo", "--out", "{file}"], "--out"),
    (["reproduce", "--out", "{file}", "--sections", "one-bar"], "--out"),
    (["stability", "OneBarTether", "--out", "{file}/x.json"], "--out"),
    (["maneuver", "optimal", "--plot", "{file}/map.png"], "--plot"),
    (["maneuver", "table", "--inclinations", "30", "--plot", "{file}/table.png"], "--plot"),
])
def test_an_output_under_a_file_is_refused_before_any_work(argv, option, tmp_path, capsys,
                                                          monkeypatch):
    """An output folder that is a file (or a file under one) is a usage error, exit 2,
    one line naming the option and the file, and nothing is computed first (demo and
    reproduce raised a bare '[Errno 17] File exists' after starting; maneuver computed
    the table, then failed to save its plot)."""
    from spintether_fmu.app import demo, report
    from spintether_fmu.cosim import maneuvering

    blocker = tmp_path / "afile"
    blocker.write_text("")
    for module, name in ((demo, "run_demo"), (report, "reproduce"),
                         (maneuvering, "optimal_spin_plane"),
                         (maneuvering, "performance_table")):
        monkeypatch.setattr(module, name, _never)
    code = main([a.format(file=blocker) for a in argv])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and option in err
    assert f"{blocker} is a file, not a folder" in err


def test_a_plot_path_that_is_a_folder_asks_for_a_file_name(tmp_path, capsys):
    assert main(["maneuver", "table", "--plot", str(tmp_path)]) == 2
    assert "is a folder; give a file name (e.g. table.png)" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"]])
def test_the_help_runs_scenarios_that_an_installed_package_has(argv, capsys):
    """The examples of `spintether --help` and `spintether run --help` run a shipped
    scenario by name (they gave scenarios/spin_hold.toml, a path only a checkout has), and
    `run --help` lists the shipped names."""
    from spintether_fmu.cosim.scenario import shipped_scenarios

    with pytest.raises(SystemExit):
        main(argv)
    text = capsys.readouterr().out
    assert "spintether run spin_hold --plot" in text and "scenarios/" not in text
    if argv[0] == "run":
        assert all(name in " ".join(text.split()) for name in shipped_scenarios())


@pytest.mark.long
def test_a_single_stability_point_is_counted_in_the_singular(capsys):
    """`spintether stability OneBarTether --set eps=0.1` computes one point: the summary
    says "1 point in ... (in-process, 1 worker)" (it said "1 points")."""
    assert main(["stability", "OneBarTether", "--set", "eps=0.1", "--workers", "0"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert "; 1 point in " in first and first.endswith("(in-process, 1 worker)")


def test_the_readme_says_how_to_get_pytest_for_the_plugin():
    """The README's pytest section tells a user of the wheel to install pytest while it is
    not a dependency (the walk found `python -m pytest`: No module named pytest)."""
    import re
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    deps = tomllib.loads((root / "pyproject.toml").read_text())["project"]["dependencies"]
    section = (root / "README.md").read_text(encoding="utf-8").split(
        "### Controller-in-the-loop tests with pytest")[1].split("\n### ")[0]
    if not any(re.match(r"pytest\b", d) for d in deps):
        assert "`pip install pytest`" in section
