"""The descent's setpoint across free travel (executor.motion.DescentSetpoint)."""

from __future__ import annotations

import numpy as np
import pytest

from touch_localizer.executor.motion import DescentSetpoint

DT = 0.001


def _run(sp: DescentSetpoint, lag: float = 0.0):
    """Step a setpoint to its end with a tip that trails it by ``lag`` m."""
    out, tip = [], 0.0
    while (step := sp.step(tip)) is not None:
        out.append(step)
        tip = max(0.0, step[0] - lag)
    return np.array(out)


def test_without_free_travel_the_setpoint_is_k_dt_speed():
    s = _run(DescentSetpoint(0.0105, 0.01, (), 0.25, 2.0, DT))
    k = np.arange(1, len(s) + 1)
    assert np.array_equal(s[:, 0], np.minimum(k * DT * 0.01, 0.0105))
    assert np.all(s[:, 1] == 0.01) and np.all(s[:, 2] == 0.0)


def test_travels_are_the_steps_floats_without_free_travel_and_none_with_it():
    for s_end, speed in ((0.0105, 0.01), (0.0371, 0.0073), (0.002, 0.02)):
        stepped = _run(DescentSetpoint(s_end, speed, (), 0.25, 2.0, DT))[:, 0]
        assert np.array_equal(DescentSetpoint(s_end, speed, (), 0.25, 2.0, DT).travels(), stepped)
    assert DescentSetpoint(0.012, 0.01, [(0.002, 0.006)], 0.25, 2.0, DT).travels() is None


@pytest.mark.parametrize("lag", [0.0, 0.0015])
def test_across_free_travel_faster_and_every_face_met_at_the_approach_speed(lag):
    free = [(0.002, 0.006), (0.010, 0.012)]
    s = _run(DescentSetpoint(0.012, 0.01, free, 0.25, 2.0, DT), lag)
    slow = _run(DescentSetpoint(0.012, 0.01, (), 0.25, 2.0, DT))
    assert s[-1, 0] == pytest.approx(0.012) and len(s) < 0.9 * len(slow)
    assert np.all(np.abs(s[:, 2]) <= 2.0 + 1e-9) and np.all(s[:, 1] <= 0.25 + 1e-12)
    tip = np.maximum(s[:, 0] - lag, 0.0)
    outside = ~np.any([(tip >= lo) & (tip < hi) for lo, hi in free], axis=0)
    # wherever the tip is outside the free travel (a face may be there) it moves slowly
    assert np.all(s[outside, 1] <= 0.01 + 1e-9)


def test_the_setpoint_is_back_at_the_approach_speed_settle_before_a_span_ends():
    settle = 0.001
    s = _run(DescentSetpoint(0.012, 0.01, [(0.002, 0.008)], 0.25, 2.0, DT, settle))
    assert s[:, 1].max() > 0.03  # it did speed up
    assert np.all(s[s[:, 0] >= 0.008 - settle, 1] <= 0.01 + 1e-9)


def test_late_cycles_advance_the_setpoint_by_the_periods_they_took():
    sp = DescentSetpoint(0.0105, 0.01, (), 0.25, 2.0, DT)
    steps = [sp.step(0.0, p)[0] for p in (1.0, 2.0, 1.0, 1.5)]
    assert steps == pytest.approx(np.array([1.0, 3.0, 4.0, 5.5]) * DT * 0.01)
    # across free travel one period a step (the fast setpoint stays within the speed limit)
    free = DescentSetpoint(0.0105, 0.01, [(0.002, 0.006)], 0.25, 2.0, DT)
    assert free.step(0.0, 2.0)[0] == pytest.approx(DT * 0.01 + 0.0)


def test_speeding_only_across_free_travel_faster_than_the_approach_speed():
    assert not DescentSetpoint(0.012, 0.01, (), 0.25, 2.0, DT).speeding
    sp = DescentSetpoint(0.012, 0.01, [(0.002, 0.008)], 0.25, 2.0, DT)
    seen = []
    tip = 0.0
    while (step := sp.step(tip)) is not None:
        seen.append((step[1] > 0.01, sp.speeding))
        tip = step[0]
    assert any(fast for fast, _ in seen) and all(fast == speeding for fast, speeding in seen)


def test_stiffen_and_soften_scale_the_lead_and_restore_the_compliant_one():
    sp = DescentSetpoint(0.012, 0.01, [(0.002, 0.008)], 0.25, 2.0, DT)
    sp.s = 0.0031
    sp.stiffen(0.002, 400.0 / 6000.0)  # a lead of 1.1 mm at 400 N/m: the same force at 6000
    assert sp.s == pytest.approx(0.002 + 0.0011 / 15.0)
    sp.s = 0.0049  # braking on the stiff axis: the tip ahead of its setpoint
    sp.soften(0.005)
    assert sp.s == pytest.approx(0.005 + 0.0011)  # led by the compliant lead again
    sp.soften(0.0119)
    assert sp.s == 0.012  # never beyond the setpoint's end
