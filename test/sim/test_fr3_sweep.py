"""A sweep over a step on the sim's fr3 robot profile (its compliant contact and estimated
wrench, docs/fr3-profile.md "Sweeps over steps"): the connector's 5 mm collar climbed, the tip
landed on it at the approach speed, slid on, and fallen into the socket, under the force limit.
"""

import numpy as np
import pytest

from touch_localizer.executor.motion import MotionConfig
from touch_localizer.executor.target import SweepSpec, TouchTarget
from touch_sim_fr3.config import SimConfig
from touch_sim_fr3.sim import Simulation
from touch_sim_fr3.touch_robot import CONTACT

DOWN = np.array([0.0, 0.0, -1.0])
BASE = 0.05  # m: the map datum in the robot frame
COLLAR = 0.005  # m: taskboard_connector's collar height (maps/taskboard_connector.yaml)
TOLERANCE = 0.0003  # m: its height_tolerance


@pytest.mark.parametrize("seed", [0, 3])
def test_a_sweep_climbs_the_collar_lands_on_it_and_falls_into_the_socket(seed):
    sim = Simulation(SimConfig(map_name="taskboard_connector", seed=seed, base_height=BASE))
    hole = sim.hole_position()
    start = hole + [-0.02, 0.0, 0.0]  # on the panel, 20 mm from the socket: across the collar
    start[2] = BASE + COLLAR + 0.001  # as the localizer starts a sweep: 1 mm above the top
    sim.robot.reset_peak_force()
    res = sim.execute(
        TouchTarget(
            start,
            DOWN,
            0.0112,  # the localizer's travel: to 1.2 mm below the socket's bottom
            0.01,
            4.0,
            sweep=SweepSpec([[hole[0], hole[1], start[2]]], 3.0, 0.0005, 0.002),
        )
    )
    # before: FAULT "force limit: 31.4-32.5 N on the probe for 5 ms" (seeds 0-3), the tip
    # meeting the collar's top at about 20 mm/s after the climb
    assert res.status == CONTACT, res.reason
    peak = sim.robot.peak_force  # the descent's impact included (about 17-20 N)
    assert peak < 0.8 * MotionConfig.max_contact_force, peak
    h = res.samples[:, 2] - BASE
    assert np.sum(np.abs(h) < 0.1e-3) >= 5  # slid on the panel
    on_collar = np.flatnonzero(np.abs(h - COLLAR) < TOLERANCE)
    assert len(on_collar) >= 5  # climbed the collar and slid on it
    # no sample of the tip on no face (up the collar's wall, or in the air above it before
    # it lands): every sample but the fall into the socket reads the panel or the collar
    tail = h[on_collar[0] :]
    falling = on_collar[0] + np.flatnonzero(tail < COLLAR - TOLERANCE)[0]
    faces = np.minimum(np.abs(h[:falling]), np.abs(h[:falling] - COLLAR))
    assert np.all(faces < TOLERANCE), h
    assert res.dropped and h[-1] < COLLAR - 0.0018  # into the (grown) socket
