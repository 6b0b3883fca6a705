"""Insertion after localization in the ROS-free sim: at the true hole the tool goes in, one
capture radius off it does not, and bad goals are refused before anything moves."""

import math

import numpy as np
import pytest

from touch_localizer.core.insertion import insertion_for
from touch_localizer.executor.target import TouchTarget
from touch_localizer.mapping.tool_model import capture_radius
from touch_sim_fr3.config import SimConfig
from touch_sim_fr3.error_knobs import ErrorKnobs
from touch_sim_fr3.sim import Simulation
from touch_sim_fr3.touch_robot import FAULT

BASE = 0.05


@pytest.fixture(scope="module")
def sim():
    # the exact figures of the insertion (README "Insertion"); fr3: test_fr3_profile.py
    return Simulation(
        SimConfig(map_name="audio_pin", seed=3, base_height=BASE, robot_profile="ideal")
    )


def _request(sim, offset=(0.0, 0.0)):
    hole = sim.hole_position() + np.array([offset[0], offset[1], 0.0])
    return insertion_for(sim.region_map, hole, sim.placement.map_rotation, BASE)


def _insert(sim, req, **change):
    args = {"entry": req.entry, "axis": req.axis, "depth": req.depth}
    args.update({"max_force": req.max_force, "time_limit": req.time_limit})
    args.update(change)
    return sim.insert(**args)


def test_pin_at_the_true_hole_goes_in_to_depth_under_the_force_limit(sim):
    req = _request(sim)
    depths = []
    res = sim.insert(
        req.entry, req.axis, req.depth, req.max_force, req.time_limit, feedback=depths.append
    )
    assert res.inserted, res.reason
    assert res.depth >= req.depth - 1e-4
    assert res.peak_force < req.max_force
    assert res.descent_time <= req.time_limit
    assert res.lateral < 0.5e-3  # compliant across the axis, yet the arm's friction held
    assert len(depths) > 10 and max(depths) == pytest.approx(res.depth, abs=2e-4)


def test_pin_offset_beyond_the_capture_radius_does_not_go_in(sim):
    off = capture_radius(sim.region_map) + 0.0015  # on the housing's top face
    res = _insert(sim, _request(sim, (off, 0.0)))
    assert not res.inserted
    assert res.depth < 0.001, res.reason  # stopped on the face, not in the bore
    assert "force limit" in res.reason or "time limit" in res.reason
    # the arm still serves: the true hole again
    assert _insert(sim, _request(sim)).inserted


@pytest.mark.parametrize(
    "change, words",
    [
        ({"entry": [math.nan, 0.0, 0.058]}, "non-finite"),
        ({"entry": [1.6, 0.0, 0.058]}, "refused"),  # out of the FR3's reach
        ({"depth": 0.05}, "insertion depth"),
        ({"axis": [0.0, 0.0, -1.5]}, "unit vector"),
        ({"axis": [0.0, -math.sin(0.2), -math.cos(0.2)]}, "off the object's approach axis"),
        ({"max_force": 0.0}, "max_force"),
    ],
)
def test_bad_goals_are_refused_and_nothing_moves(sim, change, words):
    t0, q0 = sim.robot.time, sim.robot.joint_state()[0]
    res = _insert(sim, _request(sim), **change)
    assert not res.inserted
    assert res.reason.startswith("refused") and words in res.reason
    assert sim.robot.time == t0  # no control cycle ran
    assert np.array_equal(sim.robot.joint_state()[0], q0)


def test_a_robot_with_a_displacement_error_inserts_where_it_was_commanded_to():
    # the robot executes 1.2 x each displacement from its first touch (the sim's knob): the
    # hole the localizer finds is where the robot must be commanded, 1/1.2 of the way there
    knobs = ErrorKnobs(displacement_scale=1.2)
    noisy = Simulation(
        SimConfig(
            map_name="audio_pin", seed=3, base_height=BASE, errors=knobs, robot_profile="ideal"
        )
    )
    anchor = np.array(noisy.cfg.guess, dtype=float)
    first = noisy.execute(TouchTarget(anchor, [0.0, 0.0, -1.0], 0.05, 0.015, 4.0))
    assert first.status != FAULT, first.reason
    hole = noisy.hole_position()
    lateral = np.array([*(hole[:2] - anchor[:2]), 0.0])
    # the first touch is far enough off the hole that 1.2 x misses it by more than the capture
    assert 0.2 * np.linalg.norm(lateral) > capture_radius(noisy.region_map) + 0.001
    commanded = _request(noisy, tuple(-lateral[:2] * (1 - 1 / 1.2)))
    res = _insert(noisy, commanded)
    assert res.inserted, res.reason
    assert not _insert(noisy, _request(noisy)).inserted  # the true hole, commanded: 1.2 x past it


@pytest.fixture(scope="module")
def fr3_sim():
    # the FR3's joint friction (the fr3 profile) is what drifts a laterally soft tool
    return Simulation(
        SimConfig(map_name="audio_pin_paper", seed=3, base_height=BASE, robot_profile="fr3")
    )


@pytest.mark.parametrize("angle_deg", [0, 90, 180, 270])
def test_a_pin_just_inside_the_capture_region_stays_on_its_axis_and_goes_in(fr3_sim, angle_deg):
    # 0.15 mm inside the capture region's edge (a localized run's reported hole can be that
    # close: docs/benchmarks.md, "Localized but not inserted"): the free descent is stiff
    # across the axis, so the arm's friction cannot drift the tool out of the region
    r = capture_radius(fr3_sim.region_map) - 0.00015
    u = np.array([math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))])
    res = _insert(fr3_sim, _request(fr3_sim, tuple(r * u)))
    assert res.inserted, res.reason
    assert res.lateral < r + 5e-5, f"the axis drifted to {res.lateral * 1e3:.3f} mm"
