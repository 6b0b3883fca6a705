"""The insertion goal's checks and the goal derived from a map and a reported hole."""

import math

import numpy as np
import pytest

from touch_localizer.core.insertion import (
    MAX_DEPTH,
    check_insert,
    hole_opening_height,
    insertion_depth,
    insertion_for,
)
from touch_localizer.core.region_map import load_map

DOWN = [0.0, 0.0, -1.0]


@pytest.mark.parametrize(
    "bad, words",
    [
        ({"entry": [math.nan, 0.0, 0.05]}, "non-finite"),
        ({"axis": [0.0, 0.0, -2.0]}, "unit vector"),
        ({"depth": MAX_DEPTH + 0.001}, "insertion depth"),
        ({"depth": 0.0}, "insertion depth"),
        ({"max_force": 100.0}, "max_force"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"time_limit": math.inf}, "non-finite"),
    ],
)
def test_bad_goals_are_refused_with_the_reason(bad, words):
    args = {"entry": [0.5, 0.0, 0.058], "axis": DOWN, "depth": 0.005}
    args.update({"max_force": 15.0, "time_limit": 3.0})
    args.update(bad)
    with pytest.raises(ValueError, match=words):
        check_insert(
            args["entry"], args["axis"], args["depth"], args["max_force"], args["time_limit"]
        )


def test_goal_at_a_reported_hole_sits_at_the_opening_on_the_map_axis():
    m = load_map("audio_pin")
    hole = [0.51, -0.02, 0.0531]  # a reported hole (its height is the touch's, not the rim's)
    req = insertion_for(m, hole, np.eye(3), base_height=0.05)
    assert hole_opening_height(m) == pytest.approx(0.008)  # the housing's top around the bore
    assert req.entry == pytest.approx([0.51, -0.02, 0.058])
    assert req.axis == pytest.approx(DOWN)
    # 5 mm nominal, the bore is 6 mm deep: the nominal depth
    assert req.depth == pytest.approx(0.005) == insertion_depth(m)


def test_sideways_map_inserts_along_its_normal_and_stays_above_a_shallow_floor():
    m = load_map("taskboard_probe")
    R = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # map z = robot -x
    req = insertion_for(m, [0.43, 0.01, 0.2], R, base_height=-0.45)
    assert req.axis == pytest.approx([1.0, 0.0, 0.0])
    assert req.entry[1:] == pytest.approx([0.01, 0.2])
    floor = hole_opening_height(m) - m.region_heights[m.goal_label]
    assert 0 < req.depth <= floor - 0.0005 + 1e-12
