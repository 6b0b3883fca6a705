"""spiral_registration: a sweep's drop is the hole only when the drop says so.

The robot ends a sweep when the tip falls ``drop_depth`` below the recent samples. Sliding off
the connector's collar (+5 mm) onto the panel is such a fall: the last sample is mid-fall,
0.9 mm above the panel, a height no region has. The method used to take every drop for the
hole and reported success 30 mm from it.
"""

import numpy as np

from touch_localizer.core.region_map import load_map
from touch_localizer.methods import TouchOutcome, make_method


def _after_first_touch_on_the_collar():
    m = load_map("taskboard_connector")
    method = make_method("spiral_registration", m, seed=0)
    r = method.propose()
    method.update(r, TouchOutcome(height=0.005))  # the collar
    return m, method, method.propose()


def _sweep_outcome(request, last_height):
    pts = np.asarray(request.points, float)
    hs = np.full(len(pts), 0.005)
    hs[-1] = last_height
    return TouchOutcome(height=last_height, points=pts, heights=hs, dropped=True)


def test_a_fall_off_a_raised_face_is_not_the_hole():
    _, method, sweep = _after_first_touch_on_the_collar()
    method.update(sweep, _sweep_outcome(sweep, 0.0009))
    assert not method.found and not method.done
    assert method.last_region() != "socket"


def test_a_fall_below_every_other_face_is_the_hole():
    _, method, sweep = _after_first_touch_on_the_collar()
    method.update(sweep, _sweep_outcome(sweep, -0.0021))  # stopped mid-fall into the socket
    assert method.found and method.last_region() == "socket"


def test_a_sweep_that_stops_in_the_hole_without_a_drop_flag_is_the_hole():
    _, method, sweep = _after_first_touch_on_the_collar()
    outcome = _sweep_outcome(sweep, -0.0039)  # the goal's height (-4 mm) at the last sample
    method.update(sweep, TouchOutcome(outcome.height, outcome.points, outcome.heights, False))
    assert method.found
