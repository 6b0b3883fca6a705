"""The sim's tip on a map made for a point contact (tip_radius 0) feels the map's goal: a
sphere of radius r shrinks a hole by r (core.felt_map), so the sim's tip may cost the goal
no more than one map cell at its border (docs/benchmarks.md, "The sim's tip on point-contact
maps")."""

import dataclasses

import numpy as np
import pytest
from scipy import ndimage

from touch_localizer.core.region_map import available_maps, load_map
from touch_sim_fr3.robot_model import ProbeGeometry
from touch_sim_fr3.sim import sim_tip_radius

POINT_CONTACT_MAPS = [n for n in available_maps() if load_map(n).tip_radius == 0]


def test_some_shipped_map_assumes_a_point_contact():
    assert "audio_pin" in POINT_CONTACT_MAPS


@pytest.mark.parametrize("name", POINT_CONTACT_MAPS)
def test_the_sims_tip_feels_a_point_contact_maps_goal_but_its_border_cell(name):
    m = load_map(name)
    tip = sim_tip_radius(0.0, m.tip_radius)
    ProbeGeometry(tip_radius=tip)  # a tip the sim builds
    felt_by_sim = dataclasses.replace(m, tip_radius=tip).felt()
    goal = m.felt().goal
    inner = ndimage.binary_erosion(goal)  # the goal less its border cells
    assert inner.any()
    missed = inner & ~felt_by_sim.goal
    assert not missed.any(), (
        f"{name}: a {tip * 1e3:g} mm tip misses {int(missed.sum())} of the goal's "
        f"{int(goal.sum())} cells away from its border"
    )


def test_a_configured_tip_or_the_maps_own_wins():
    assert sim_tip_radius(0.002, 0.0) == 0.002
    assert sim_tip_radius(0.0, 0.0005) == 0.0005
    assert np.isclose(sim_tip_radius(0.0, 0.0), 0.0001)
