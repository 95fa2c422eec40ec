"""The tolerance band and the tube in time (src/ppc_cosim/cosim/compare/tolerance.py)."""

from __future__ import annotations

import numpy as np
import pytest

from ppc_cosim.cosim.compare.tolerance import band, parse_rules, window_extremes
from ppc_cosim.errors import PpcCosimError

from .conftest import write_csv


def _brute_extremes(t_ref, y_ref, t, dt, fine=2001):
    """min/max of the polyline over [t - dt, t + dt]: dense sampling plus every sample inside."""
    low, high = [], []
    for centre in t:
        s = np.linspace(centre - dt, centre + dt, fine)
        values = [np.interp(s, t_ref, y_ref)]
        inside = (t_ref >= centre - dt) & (t_ref <= centre + dt)
        values.append(y_ref[inside])
        every = np.concatenate(values)
        low.append(every.min())
        high.append(every.max())
    return np.array(low), np.array(high)


def test_without_a_tube_the_band_is_atol_plus_rtol_times_the_reference():
    """dt = 0: lower, upper = a -+ (atol + rtol |a|) at every sample."""
    t = np.linspace(0, 1, 11)
    a = np.sin(7 * t) - 0.3
    lower, upper = band(t, a, np.arange(11), 1e-3, 0.1, 0.0)
    np.testing.assert_allclose(upper - a, 1e-3 + 0.1 * np.abs(a), rtol=0, atol=1e-15)
    np.testing.assert_allclose(a - lower, 1e-3 + 0.1 * np.abs(a), rtol=0, atol=1e-15)


@pytest.mark.parametrize("dt", [0.0004, 0.013, 0.05, 0.31])
def test_window_extremes_equal_a_brute_force_search(dt):
    """The sparse-table min/max over [t - dt, t + dt] equals dense sampling of the polyline (random data)."""
    rng = np.random.default_rng(7)
    t_ref = np.cumsum(rng.uniform(0.001, 0.02, 200))
    y_ref = rng.normal(size=200)
    t = rng.uniform(t_ref[0], t_ref[-1], 60)
    low, high = window_extremes(t_ref, y_ref, t, dt)
    brute_low, brute_high = _brute_extremes(t_ref, y_ref, t, dt)
    # dense sampling finds the ends of the window only to within its spacing: allow the slope times that
    slack = np.max(np.abs(np.diff(y_ref) / np.diff(t_ref))) * (2 * dt / 2000)
    assert np.all(low <= brute_low + 1e-12) and np.all(low >= brute_low - slack)
    assert np.all(high >= brute_high - 1e-12) and np.all(high <= brute_high + slack)


def test_the_tube_is_the_envelope_of_rectangles_round_the_reference_points():
    """A step from 0 to 1 between 1.0 and 1.1 s, dt = 0.05: the band at 1.06 s reaches 1 + atol, not 0.6."""
    t = np.array([0.0, 1.0, 1.1, 2.0])
    y = np.array([0.0, 0.0, 1.0, 1.0])
    lower, upper = band(t, y, np.array([1]), 0.01, 0.0, 0.05)
    assert lower[0] == pytest.approx(-0.01) and upper[0] == pytest.approx(0.5 + 0.01)
    low, high = window_extremes(t, y, np.array([1.06]), 0.05)
    assert low[0] == pytest.approx(0.1) and high[0] == pytest.approx(1.0)


def _square(t, switch):
    return np.where(t < switch - 1e-12, 10.0, -10.0)


def test_a_switching_torque_one_step_late_fails_point_by_point_and_passes_in_a_one_step_tube(cli, tmp_path):
    """tau switching at 1.001 s, not 1.000 s: 20 N m off at 1.000 s without a tube, within it at dt = 1 ms."""
    t = np.round(np.arange(0, 2001) * 0.001, 12)
    ref = write_csv(tmp_path / "a.csv", {"time": t, "controller.tau[1]": _square(t, 1.0)})
    late = write_csv(tmp_path / "b.csv", {"time": t, "controller.tau[1]": _square(t, 1.001)})
    strict = cli("compare", ref, late, "--tube-dt", "0")
    assert strict.code == 1 and "(from t = 1.000 s)" in strict.out
    assert "2.000e+01" in strict.out
    tube = cli("compare", ref, late, "--tube-dt", "0.001")
    assert tube.code == 0, tube.out
    assert "time tube +-0.001 s" in tube.out


def test_on_different_grids_the_default_tube_is_the_coarser_step(cli, tmp_path):
    """One switching torque sampled at 1 ms and at 2.5 ms passes by default (tube 2.5 ms), fails at dt = 0."""
    fine = np.round(np.arange(0, 2001) * 0.001, 12)
    coarse = np.round(np.arange(0, 801) * 0.0025, 12)
    ref = write_csv(tmp_path / "a.csv", {"time": fine, "tau": _square(fine, 1.0)})
    other = write_csv(tmp_path / "b.csv", {"time": coarse, "tau": _square(coarse, 1.0)})
    default = cli("compare", ref, other)
    assert default.code == 0 and "time tube +-0.0025 s" in default.out
    assert cli("compare", ref, other, "--tube-dt", "0").code == 1


def test_the_tube_does_not_hide_an_offset_of_a_smooth_signal(cli, tmp_path):
    """sin(t) + 0.01 is outside a 1 ms tube: the tube widens by at most |slope| dt = 1e-3."""
    t = np.round(np.arange(0, 1001) * 0.001, 12)
    ref = write_csv(tmp_path / "a.csv", {"time": t, "x": np.sin(t)})
    off = write_csv(tmp_path / "b.csv", {"time": t, "x": np.sin(t) + 0.01})
    assert cli("compare", ref, off, "--tube-dt", "0.001").code == 1


def test_per_signal_tolerances_take_the_last_pattern_that_matches():
    """--atol 1e-6 --atol 'controller.*=1e-3' --atol 'controller.tau[2]=5': each name gets its last match."""
    rules = parse_rules("--atol", ["1e-6", "controller.*=1e-3", "controller.tau[2]=5"], 1e-9, None)
    assert rules.value_for("plant.q[1]") == 1e-6
    assert rules.value_for("controller.tau[1]") == 1e-3
    assert rules.value_for("controller.tau[2]") == 5.0


def test_rtol_must_stay_below_one():
    """rtol >= 1 would make the band's lower edge decrease with the reference: refused."""
    with pytest.raises(PpcCosimError, match="0 <= rtol < 1"):
        parse_rules("--rtol", ["1"], 1e-5, 1.0)
