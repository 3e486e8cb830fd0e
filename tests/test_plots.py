"""Figures of results (spintether_fmu.cosim.plots, Result.plot) and the [plot] table of
scenario files (issue: plots that cannot be read): instance-qualified labels, instances of
one variable overlaid with a legend, degrees, a time axis with its unit, screen-sized
figures, derived series."""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest

from spintether_fmu.cosim.plots import DerivedSeries, average, delay, peak, time_axis
from spintether_fmu.cosim.results import Result
from spintether_fmu.cosim.scenario import ScenarioError, load_scenario, run_scenario
from fmu_cases import fmu_file
from test_master import SCENARIO as MASTER_SCENARIO

matplotlib.use("Agg")


def synthetic(names_units: dict[str, str], model: str = "TwoBarTether", n: int = 201) -> Result:
    """A result over two orbits (0..4π) whose series k is sin(t + k) (in its unit)."""
    r = Result(list(names_units), dict(names_units))
    t = np.linspace(0.0, 4 * math.pi, n)
    for tk in t:
        r.record(float(tk), np.array([math.sin(tk + k) for k in range(len(names_units))]))
    r.metadata["fmus"] = {name.split(".")[0]: {"model": model} for name in names_units}
    return r


def test_instances_of_one_variable_share_a_panel_in_degrees_against_orbits():
    """Three instances of bend_angle (rad) are one panel, legend = the instance names,
    y in degrees; a single series keeps its instance in the label; the time axis of the
    two-bar tether (ν, 2π per orbit) is in orbits."""
    r = synthetic({"constant.bend_angle": "rad", "energy.bend_angle": "rad",
                   "lqr.bend_angle": "rad", "lqr.eps1": "1"})
    fig = r.plot()
    first, second = fig.axes[:2]
    assert first.get_ylabel() == "bend_angle [deg]"
    assert [t.get_text() for t in first.get_legend().get_texts()] == ["constant", "energy",
                                                                      "lqr"]
    np.testing.assert_allclose(first.lines[1].get_ydata(), np.degrees(r["energy.bend_angle"]))
    np.testing.assert_allclose(first.lines[0].get_xdata(), r.time / (2 * math.pi))
    assert second.get_ylabel() == "lqr.eps1" and second.get_legend() is None
    assert second.get_xlabel() == "orbits (argument of latitude ν / 2π)"
    assert {ln.get_color() for ln in first.lines} == {"C0", "C1", "C2"}
    assert second.lines[0].get_color() == "C2"       # lqr keeps its colour in every panel


def test_a_bare_plot_of_many_series_stays_screen_sized():
    """28 distinct series (a bare result.plot() of every output of the two-bar FMU): five
    columns of at most six panels, under 1400 px tall at the saved 110 dpi."""
    r = synthetic({f"t.v{k}": "1" for k in range(28)})
    fig = r.plot()
    width, height = fig.get_size_inches() * 110
    assert len([ax for ax in fig.axes if ax.get_visible()]) == 28
    assert height < 1400 and width < 2600
    columns: dict[int, list] = {}
    for ax in fig.axes:
        if ax.get_visible():
            columns.setdefault(ax.get_subplotspec().colspan.start, []).append(ax)
    assert len(columns) == 5
    for axes in columns.values():        # each column's lowest panel says what time is
        assert [bool(ax.get_xlabel()) for ax in axes] == [False] * (len(axes) - 1) + [True]


@pytest.mark.parametrize("model, label", [
    ("SpinningTether", "orbits (dimensionless time τ / 2π)"),
    ("TetheredFormation", "time t [s]"),
    ("SomeoneElsesModel", "time")])
def test_the_time_axis_says_what_time_is(model, label):
    scale, text = time_axis({"fmus": {"a": {"model": model}}})
    assert text == label and scale == (2 * math.pi if "orbits" in label else 1.0)


def test_window_functions_on_a_sine():
    """sin t on an even grid: peak over 2π is 1 (once a whole period has passed), the
    mean over 2π is 0, a delay by π/2 gives -cos t."""
    t = np.linspace(0, 6 * math.pi, 3001)
    x = np.sin(t)
    late = t >= 2 * math.pi
    np.testing.assert_allclose(peak(t, x, 2 * math.pi)[late], 1.0, atol=2e-6)
    np.testing.assert_allclose(average(t, x, 2 * math.pi)[late], 0.0, atol=1e-6)
    assert np.isnan(average(t, x, 2 * math.pi)[t < 2 * math.pi - 1e-9]).all()
    np.testing.assert_allclose(delay(t, x, math.pi / 2)[t > 2], -np.cos(t[t > 2]), atol=1e-6)


def test_a_derived_pointing_error_is_the_angle_to_the_commanded_normal():
    """arccos of kB . (0, -sin β, cos β) (the scenarios' pointing error) is the angle
    between a unit vector tilted by 0.1 rad from the normal and that normal."""
    beta = math.radians(70)
    n = np.array([0.0, -math.sin(beta), math.cos(beta)])
    axis = np.cross(n, [1.0, 0.0, 0.0])
    axis /= np.linalg.norm(axis)
    k = n * math.cos(0.1) + np.cross(axis, n) * math.sin(0.1)
    r = Result(["c.kB_y", "c.kB_z"])
    r.record(0.0, np.array([k[1], k[2]]))
    r.record(1.0, np.array([n[1], n[2]]))
    series = DerivedSeries("c.pointing_error", "arccos(clip(-c.kB_y * sin(70 * deg) + "
                           "c.kB_z * cos(70 * deg), -1, 1))", "rad")
    # kB_x does not enter: the commanded normal has no x component (θ = 0)
    np.testing.assert_allclose(series.evaluate(r), [0.1, 0.0], atol=1e-7)
    assert series.series == ["c.kB_y", "c.kB_z"]


@pytest.mark.parametrize("expression, message", [
    ("__import__('os')", "only the functions"),
    ("c.x.__class__", "<fmu>.<variable>"),
    ("c.x[0]", "Subscript is not allowed"),
    ("lambda: 0", "Lambda is not allowed"),
    ("open('f')", "only the functions"),
    ("c.x + y", "unknown name 'y'"),
    ("c.x +", "is not an expression"),
    ("'text'", "is not a number")])
def test_derived_expressions_hold_arithmetic_on_series_only(expression, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace("[", r"\[")):
        DerivedSeries("d", expression)


def test_a_bound_is_a_dashed_line_in_the_panels_of_its_variable_read_from_zero():
    """bounds = {current_peak: 1.0}: one dashed black line at 1 A (legend "bound 1 A") in
    the panel of the two instances' current_peak, whose y axis then starts at zero (the use
    of the bound is read against it); the other panel has none."""
    r = Result(["a.current_peak", "b.current_peak", "a.angle"],
               {"a.current_peak": "A", "b.current_peak": "A", "a.angle": "rad"})
    for t in np.linspace(0.0, 4 * math.pi, 101):     # peaks between 0.5 and 0.9 A
        r.record(float(t), np.array([0.7 + 0.2 * math.sin(t), 0.7, math.sin(t)]))
    fig = r.plot(bounds={"current_peak": 1.0})
    peak, angle = fig.axes[:2]
    bound = [ln for ln in peak.lines if ln.get_gid() == "bound"]
    assert len(bound) == 1 and list(bound[0].get_ydata()) == [1.0, 1.0]
    assert bound[0].get_linestyle() == "--" and bound[0].get_color() == "k"
    assert [t.get_text() for t in peak.get_legend().get_texts()] == ["a", "b", "bound 1 A"]
    assert peak.get_ylim() == pytest.approx((0.0, 1.08))
    assert not [ln for ln in angle.lines if ln.get_gid() == "bound"]


def test_a_single_curve_with_a_bound_is_named_in_a_legend():
    """A bound beside one curve: the legend says which line is the curve, which the bound;
    a bound in rad is drawn in degrees like its curve."""
    r = synthetic({"a.angle": "rad"})
    ax = r.plot(bounds={"a.angle": 0.5}).axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        "a.angle", f"bound {math.degrees(0.5):g} deg"]


def test_initial_makes_the_change_since_the_start():
    """x - initial(x) is 0 at the first output and x - x[0] after: a semi-major axis
    change in km instead of 7.078e6 m drawn with an offset."""
    r = synthetic({"c.semi_major_axis": "m"})
    change = DerivedSeries("c.change", "(c.semi_major_axis - initial(c.semi_major_axis)) "
                           "/ 1000", "km").evaluate(r)
    np.testing.assert_allclose(change, (r["c.semi_major_axis"] - r["c.semi_major_axis"][0])
                               / 1000)
    assert change[0] == 0.0


@pytest.mark.parametrize("variables, label", [
    (["current", "orbit_mean_current"], "current [A]"),
    (["kB_x", "kB_y"], "kB [A]"),
    (["power", "current"], "[A]")])
def test_a_panel_of_several_variables_is_labelled_by_the_words_they_share(variables, label):
    """The legend names each curve; the y label says what they share (leading or trailing
    words) and the unit."""
    from spintether_fmu.cosim.plots import Curve, Panel

    panel = Panel([Curve(f"r.{v}", np.zeros(3), "A") for v in variables])
    assert panel.ylabel() == label
    assert panel.legend_labels() == [f"r.{v}" for v in variables]


#: the damped oscillator of the master's scenario tests, with a [plot] that derives a series
SCENARIO = MASTER_SCENARIO.replace("rtol = 1e-9\n", 'rtol = 1e-9\noutputs = ["osc.x", "osc.v", '
                                   '"osc.u"]\n').split("[plot]")[0] + """[plot]
variables = ["osc.energy_like", ["osc.x", "osc.v"], "osc.u"]
log = ["energy_like"]

[plot.derived]
"osc.energy_like" = {{ expression = "osc.v ** 2 + 4 * osc.x ** 2", unit = "m2/s2" }}
"""


@pytest.fixture(scope="module")
def harmonic():
    return fmu_file("test:harmonic")


def test_a_scenario_plots_its_derived_series(harmonic, tmp_path):
    """[plot.derived] of a damped oscillator: v² + ω²x² (twice its energy) is plotted on a
    log axis; a nested list is one panel with both curves; the PNG is written."""
    path = tmp_path / "damped.toml"
    path.write_text(SCENARIO.format(fmu=harmonic))
    result = run_scenario(path, out_dir=tmp_path / "out", plot=True)
    assert (tmp_path / "out" / "damped.png").stat().st_size > 10_000
    scenario = load_scenario(path)
    try:
        from spintether_fmu.cosim.scenario import plot_scenario

        fig = plot_scenario(scenario, result)
    finally:
        scenario.close()
    energy, states = fig.axes[:2]
    assert energy.get_yscale() == "log" and energy.get_ylabel() == "osc.energy_like [m2/s2]"
    np.testing.assert_allclose(energy.lines[0].get_ydata(),
                               result["osc.v"] ** 2 + 4 * result["osc.x"] ** 2)
    assert [t.get_text() for t in states.get_legend().get_texts()] == ["osc.x", "osc.v"]
    # twice the energy decays under the damper: ten times smaller at the end
    assert energy.lines[0].get_ydata()[-1] < 0.1 * energy.lines[0].get_ydata()[0]


@pytest.mark.parametrize("change, message", [
    (('"osc.energy_like", ["osc.x"', '"osc.energy_lik", ["osc.x"'),
     "'osc.energy_lik' is neither recorded ([simulation] outputs) nor derived ([plot.derived]); "
     "did you mean 'osc.energy_like'?"),
    (("osc.v ** 2 +", "osk.v ** 2 +"), "no FMU named 'osk' (in osk.v); did you mean 'osc'?"),
    (('outputs = ["osc.x", "osc.v", "osc.u"]', 'outputs = ["osc.x", "osc.u"]'),
     "osc.v is not recorded; add it to [simulation] outputs"),
    (('log = ["energy_like"]', 'log = "energy_like"'), "log must be a list"),
    (("unit = \"m2/s2\"", "units = \"m2/s2\""), "unknown key 'units' (did you mean 'unit'?)"),
    (('log = ["energy_like"]', 'bounds = { u = "high" }'), "bounds 'u'"),
    (('log = ["energy_like"]', 'bounds = ["u"]'), "bounds must be a table"),
])
def test_plot_table_mistakes_are_named_before_the_run(harmonic, tmp_path, change, message):
    text = SCENARIO.format(fmu=harmonic)
    assert change[0] in text
    path = tmp_path / "broken.toml"
    path.write_text(text.replace(change[0], change[1], 1))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path).close()
    assert message in str(err.value) and "broken.toml" in str(err.value)


# ---- the other views of a result: pandas, the .npz read without us -----------------------

def test_to_pandas_keeps_names_units_and_time():
    pd = pytest.importorskip("pandas")
    r = synthetic({"a.angle": "rad", "a.cmd": "A"})
    frame = r.to_pandas()
    assert isinstance(frame, pd.DataFrame) and list(frame.columns) == ["a.angle", "a.cmd"]
    assert frame.index.name == "time"
    np.testing.assert_array_equal(frame.index.to_numpy(), r.time)
    np.testing.assert_array_equal(frame["a.cmd"].to_numpy(), r["a.cmd"])
    assert frame.attrs["units"] == {"a.angle": "rad", "a.cmd": "A"}
    assert list(r.to_pandas(["cmd"]).columns) == ["a.cmd"]


def test_npz_metadata_is_readable_json_text(tmp_path):
    """numpy alone reads the metadata of a saved result as a JSON string (version 2);
    a version 1 file (JSON as uint8 bytes) still loads."""
    import json

    r = synthetic({"a.angle": "rad"})
    r.metadata["note"] = "ν"
    path = r.save(tmp_path / "r.npz")
    with np.load(path) as data:
        meta = json.loads(str(data["meta.json"]))
        assert data["meta.json"].dtype.kind == "U"
        arrays = dict(data)
    assert meta["version"] == 2 and meta["units"] == {"a.angle": "rad"}
    assert meta["metadata"]["note"] == "ν"
    meta["version"] = 1
    arrays["meta.json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(tmp_path / "v1.npz", **arrays)
    old = Result.load(tmp_path / "v1.npz")
    np.testing.assert_array_equal(old["a.angle"], r["a.angle"])

