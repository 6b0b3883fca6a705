"""The ROS-free sim core: scene from maps, touches, faults, sweeps, placement, error knobs."""

import numpy as np
import pytest

from touch_localizer.core.region_map import available_maps, load_map
from touch_localizer.executor.target import SweepSpec, TouchTarget
from touch_sim_fr3.config import SimConfig
from touch_sim_fr3.error_knobs import DisplacementModel, ErrorKnobs
from touch_sim_fr3.placement import hole_opening_map
from touch_sim_fr3.robot_model import ProbeGeometry
from touch_sim_fr3.scene import NORMAL_AXES, Placement, build_scene
from touch_sim_fr3.sim import Simulation
from touch_sim_fr3.surface import grid_from_map, merge_boxes
from touch_sim_fr3.touch_robot import CONTACT, FAULT, NO_CONTACT

DOWN = np.array([0.0, 0.0, -1.0])
BASE = 0.05  # m: map datum height in the robot frame used below
IDEAL = {"robot_profile": "ideal"}  # these tests check the sim's exactness


@pytest.fixture(scope="module")
def sim():
    # exact heights and kinematics (the fr3 profile: test_fr3_profile.py)
    return Simulation(SimConfig(map_name="audio_socket", seed=3, base_height=BASE, **IDEAL))


def _above(sim, map_xy, clearance=0.003):
    """Start point (robot frame) above a map point, clear of the highest face."""
    top = float(sim.region_map.region_heights.max())
    return sim.placement.to_robot(np.array([map_xy[0], map_xy[1], top + clearance]))


@pytest.mark.parametrize("name", available_maps())
def test_scene_compiles_for_every_shipped_map(name):
    rm = load_map(name)
    grid = grid_from_map(rm)
    boxes = merge_boxes(grid)
    # The boxes tile the grid exactly: total area and the height under every box centre.
    area = float(np.sum(4 * boxes.half[:, 0] * boxes.half[:, 1]))
    xmin, xmax, ymin, ymax = grid.extent()
    assert area == pytest.approx((xmax - xmin) * (ymax - ymin), rel=1e-9)
    assert np.allclose(grid.height_at(boxes.center), boxes.top)
    placement = Placement(np.eye(3), 0.0, np.array([0.5, 0.0, BASE]))
    scene = build_scene(grid, placement, ProbeGeometry(tip_radius=max(rm.tip_radius, 0.0005)))
    assert scene.model.nu == 7 and scene.model.nq == 7
    assert scene.info["n_boxes"] == len(boxes.top)


def test_guess_lands_on_drawn_map_point(sim):
    from touch_localizer.core.trials import draw_first_touch

    guess = np.asarray(sim.cfg.guess)
    in_map = sim.placement.to_map(guess)
    assert np.allclose(in_map[:2], sim.p0, atol=1e-12)
    # The same p0 as the oracle benchmark's trial 0 of seed 3 (touch-bench).
    expected_p0 = draw_first_touch(sim.region_map, np.random.default_rng([3, 0]))
    assert np.allclose(sim.p0, expected_p0)
    t, _ = sim.object_pose()
    assert t @ sim.placement.normal == pytest.approx(BASE)
    # The hole is where the trial says: guess + R (goal - p0) in the plane.
    goal = sim.region_map.goal_centroid()
    expected = guess[:2] + (goal - sim.p0)
    assert np.allclose(sim.hole_position()[:2], expected, atol=1e-12)


def test_three_faces_heights_within_10um(sim):
    rm = sim.region_map
    goal = rm.goal_centroid()
    # panel (outside the housing), housing top (between hole and rim), hole bottom (centre)
    faces = {"panel": goal + [0.015, 0.0], "housing": goal + [0.0, 0.005], "hole": goal}
    for name, xy in faces.items():
        res = sim.execute(TouchTarget(_above(sim, xy), DOWN, 0.02, 0.02, 4.0))
        assert res.status == CONTACT, (name, res.reason)
        expected = BASE + float(rm.region_heights[rm.region_names.index(name)])
        assert abs(res.point[2] - expected) < 10e-6, (name, res.point[2] - expected)
        assert res.lateral_error < 0.2e-3
        assert res.force > 4.0
        assert res.sim_time < 2.5


def test_target_over_hole_reaches_its_bottom(sim):
    res = sim.execute(
        TouchTarget(_above(sim, sim.region_map.goal_centroid()), DOWN, 0.02, 0.02, 4.0)
    )
    assert res.status == CONTACT
    bottom = BASE + float(sim.region_map.region_heights[sim.region_map.goal_label])
    assert res.point[2] == pytest.approx(bottom, abs=10e-6)


def test_off_the_object_is_no_contact(sim):
    rm = sim.region_map
    xmin, xmax, _, _ = rm.extent()
    off = np.array([xmax + sim.cfg.scene.outside_margin + 0.01, 0.0])  # beyond the outside surface
    res = sim.execute(TouchTarget(_above(sim, off), DOWN, 0.012, 0.02, 4.0))
    assert res.status == NO_CONTACT, res.reason
    assert res.travel == pytest.approx(0.012, abs=2e-4)


@pytest.mark.parametrize(
    "bad, words",
    [
        ({"start": [np.nan, 0.0, 0.06]}, "non-finite"),
        ({"approach": [0.0, 0.0, -2.0]}, "unit vector"),
        ({"start": [1.5, 0.0, 0.06]}, "unreachable"),
        ({"max_travel": -0.01}, "max_travel"),
    ],
)
def test_bad_targets_fault_with_reason_and_robot_keeps_working(sim, bad, words):
    args = {
        "start": _above(sim, sim.region_map.goal_centroid() + [0.015, 0.0]),
        "approach": DOWN,
        "max_travel": 0.02,
        "speed": 0.02,
        "force_threshold": 4.0,
    }
    args.update(bad)
    res = sim.execute(TouchTarget(**args))
    assert res.status == FAULT
    assert words in res.reason
    ok = sim.execute(
        TouchTarget(
            _above(sim, sim.region_map.goal_centroid() + [0.015, 0.0]), DOWN, 0.02, 0.02, 4.0
        )
    )
    assert ok.status == CONTACT


def test_sweep_over_the_hole_drops_into_it(sim):
    goal = sim.region_map.goal_centroid()
    start = _above(sim, goal + [-0.004, 0.0])
    end = _above(sim, goal + [0.004, 0.0])
    res = sim.execute(
        TouchTarget(start, DOWN, 0.02, 0.02, 4.0, sweep=SweepSpec([end], 3.0, 0.0005, 0.001))
    )
    assert res.status == CONTACT, res.reason
    assert res.dropped
    housing = BASE + 0.008
    assert np.all(np.abs(res.samples[:3, 2] - housing) < 0.1e-3)  # slid on the housing top
    assert res.samples[-1, 2] < housing - 0.0009  # fell by the drop depth (1 mm, bumps aside)
    # It fell in near the hole, before reaching the far rim.
    hole_xy = sim.hole_position()[:2]
    assert np.linalg.norm(res.samples[-1, :2] - hole_xy) < 1.75e-3


def test_displacement_knob_scales_execution_and_reports_commanded_frame():
    dm = DisplacementModel(ErrorKnobs(displacement_scale=1.2))
    first = np.array([0.5, 0.0, 0.06])
    assert np.allclose(dm.command(first, DOWN), first)
    cmd = first + [0.01, -0.005, 0.0]
    executed = dm.command(cmd, DOWN)
    assert np.allclose(executed[:2] - first[:2], 1.2 * (cmd[:2] - first[:2]))
    reported = dm.report(executed + [0.0, 0.0, -0.01], DOWN)
    assert np.allclose(reported[:2], cmd[:2]) and reported[2] == pytest.approx(0.05)


def test_the_start_line_names_the_error_knobs_that_are_on():
    assert ErrorKnobs().log_note() == "" and ErrorKnobs(seed=4).log_note() == ""
    knobs = ErrorKnobs(displacement_scale=1.2, height_noise=0.0002)
    assert knobs.log_note() == "; error knobs: displacement_scale 1.2, height_noise 0.0002"


def test_sideways_object_touched_along_x():
    cfg = SimConfig(
        map_name="stepped_block",
        normal_axis="-x",
        guess=(0.0, 0.0, 0.5),
        base_height=-0.56,
        seed=1,
        **IDEAL,
    )
    sim = Simulation(cfg)
    approach = np.array([1.0, 0.0, 0.0])
    assert np.allclose(-sim.placement.normal, approach)
    hole = sim.hole_position()
    res = sim.execute(TouchTarget([0.56 - 0.012, hole[1], hole[2]], approach, 0.02, 0.02, 4.0))
    assert res.status == CONTACT, res.reason
    rm = sim.region_map
    bottom = float(rm.region_heights[rm.goal_label])
    # Height along the normal (-x): -(x) - base_height.
    assert -res.point[0] - (-0.56) == pytest.approx(bottom, abs=10e-6)


def test_hole_opening_is_at_the_rim_height():
    rm = load_map("audio_socket")
    top = hole_opening_map(rm)
    assert top[2] == pytest.approx(0.008)
    assert np.allclose(top[:2], rm.goal_centroid())


def test_normal_axes_are_proper_rotations():
    for R in NORMAL_AXES.values():
        assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)


def test_the_object_s_boxes_are_world_geoms_at_their_placed_poses(sim):
    """World geoms (MuJoCo's broadphase passes over every geom of a body at every step:
    docs/fr3-profile.md, "Speed"), each box at placement x its map pose."""
    m, d = sim.robot.model, sim.robot.data
    boxes = [i for i in range(m.ngeom) if m.geom(i).name.startswith("obj_")]
    assert len(boxes) == sim.scene.info["n_boxes"] > 0
    assert all(m.geom_bodyid[i] == 0 for i in boxes)
    b = sim.scene.boxes
    centre = np.array([b.center[0, 0], b.center[0, 1], 0.0])
    xy = d.geom_xpos[boxes[0]] - sim.placement.to_robot(centre)  # along the normal: its height
    assert np.allclose(xy - (xy @ sim.placement.normal) * sim.placement.normal, 0.0, atol=1e-12)


def test_start_inside_the_object_is_a_collision_fault(sim):
    inside = sim.placement.to_robot(np.array([0.0, 0.0, -0.01]))  # below the panel surface
    res = sim.execute(TouchTarget(inside, DOWN, 0.02, 0.02, 4.0))
    assert res.status == FAULT and "collision" in res.reason
    ok = sim.execute(
        TouchTarget(
            _above(sim, sim.region_map.goal_centroid() + [0.015, 0.0]), DOWN, 0.02, 0.02, 4.0
        )
    )
    assert ok.status == CONTACT


def test_torques_respect_fr3_limits_and_rate_limit(sim):
    from touch_sim_fr3.robot_model import TORQUE_LIMITS

    ctrl = sim.robot.ctrl
    taus = []
    original = ctrl.torque

    def recording(*args, **kwargs):
        tau = original(*args, **kwargs)
        taus.append(tau.copy())
        return tau

    ctrl.torque = recording
    try:
        res = sim.execute(
            TouchTarget(
                _above(sim, sim.region_map.goal_centroid() + [0.0, 0.005]), DOWN, 0.02, 0.02, 4.0
            )
        )
    finally:
        del ctrl.torque
    assert res.status == CONTACT
    taus = np.array(taus)
    assert len(taus) > 500
    assert np.all(np.abs(taus) <= TORQUE_LIMITS + 1e-9)
    assert np.max(np.abs(np.diff(taus, axis=0))) <= 1.0 + 1e-9  # 1 Nm per 1 ms sample


def test_renderer_writes_pngs_or_says_why(tmp_path):
    import mujoco

    from touch_sim_fr3.render import SnapshotRenderer
    from touch_sim_fr3.surface import step_test_grid

    scene = build_scene(
        step_test_grid(0.0005), Placement(np.eye(3), 0.0, np.array([0.5, 0, BASE])), ProbeGeometry()
    )
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    messages = []
    r = SnapshotRenderer(scene.model, tmp_path, width=160, height=120, log=messages.append)
    if not r.ok:
        assert messages and "OpenGL" in messages[0]
        pytest.skip(f"no usable OpenGL here: {r.reason}")
    paths = r.snapshot(data, "t")
    r.add_frame(data)
    gif = r.write_gif("run")
    r.close()
    from PIL import Image

    assert len(paths) == 2 and all(p.is_file() for p in paths)
    img = np.asarray(Image.open(paths[0]))
    assert img.shape == (120, 160, 3) and img.std() > 5  # not a blank frame
    assert gif is not None and gif.is_file()


def test_yawed_object_hole_found_where_ground_truth_says():
    sim = Simulation(
        SimConfig(map_name="stepped_block", seed=4, yaw=0.5, base_height=BASE, **IDEAL)
    )
    rm = sim.region_map
    hole = sim.hole_position()
    # The yaw is about the normal: the hole moves off where a yaw-free placement puts it.
    from touch_sim_fr3.placement import placement_from_p0

    p_no_yaw = placement_from_p0(sim.p0, np.asarray(sim.cfg.guess), np.eye(3), BASE, 0.0)
    assert np.linalg.norm(p_no_yaw.to_robot(hole_opening_map(rm))[:2] - hole[:2]) > 1e-3
    res = sim.execute(TouchTarget([hole[0], hole[1], BASE + 0.012], DOWN, 0.02, 0.02, 4.0))
    assert res.status == CONTACT
    assert res.point[2] == pytest.approx(BASE + rm.region_heights[rm.goal_label], abs=10e-6)


def test_perturbed_object_differs_from_its_map():
    knobs = ErrorKnobs(region_height_noise=0.0005, object_scale=1.05, seed=2)
    sim = Simulation(
        SimConfig(map_name="audio_socket", seed=3, base_height=BASE, errors=knobs, **IDEAL)
    )
    rm = sim.region_map
    assert sim.grid.resolution == pytest.approx(rm.resolution * 1.05)
    # The housing top is no longer at its map height (same face, offset height).
    xy = rm.goal_centroid() + [0.0, 0.005]
    res = sim.execute(TouchTarget(_above(sim, xy), DOWN, 0.02, 0.02, 4.0))
    assert res.status == CONTACT
    built = float(sim.grid.height_at(sim.placement.to_map(res.point)[None, :2])[0])
    assert res.point[2] - BASE == pytest.approx(built, abs=10e-6)
    assert abs(built - 0.008) > 1e-5


def test_controller_model_matches_the_plant():
    """Pinocchio (the controller's model) and MuJoCo (the plant) are the same rigid bodies."""
    import mujoco
    import pinocchio as pin

    from touch_sim_fr3.kinematics import READY_Q
    from touch_sim_fr3.robot_model import TIP_SITE, pinocchio_model, robot_spec

    probe = ProbeGeometry(tip_radius=0.001)
    model = robot_spec(probe).compile()
    data = mujoco.MjData(model)
    pm = pinocchio_model(probe)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = READY_Q + rng.uniform(-0.3, 0.3, 7)
        dq = rng.uniform(-0.5, 0.5, 7)
        data.qpos[:], data.qvel[:] = q, dq
        mujoco.mj_forward(model, data)
        nle = pin.nonLinearEffects(pm.model, pm.data, q, dq)
        assert np.allclose(nle, data.qfrc_bias, atol=1e-8)
        pin.framesForwardKinematics(pm.model, pm.data, q)
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE)
        assert np.allclose(pm.data.oMf[pm.tip_frame].translation, data.site_xpos[site], atol=1e-9)


def test_the_law_acts_on_the_tip_pose_at_the_q_it_is_given(sim):
    """torque() reads the tip's pose through a proxy into Pinocchio's data made once: it is
    the pose at each call's q (as a fresh forward kinematics gives it), and the pose the
    previous call returned is not overwritten by the next."""
    from touch_sim_fr3.controller import CartesianImpedance

    robot = sim.robot
    ctrl = CartesianImpedance(robot.pm, robot.ctrl.gains, robot.ctrl.friction, robot.dt)
    rng = np.random.default_rng(1)
    q0, dq = robot.q.copy(), np.zeros(7)
    ctrl.start(q0, dq)
    seen = []
    for _ in range(3):
        q = q0 + rng.uniform(-0.01, 0.01, 7)
        ctrl.torque(q, dq, integrate=False)
        seen.append((q, ctrl.p, ctrl.R))
    for q, p, R in seen:
        p_fk, R_fk = ctrl.tip_pose(q)
        assert np.array_equal(p, p_fk) and np.array_equal(R, R_fk)


def test_shipped_params_file_names_only_known_settings():
    from pathlib import Path

    from touch_sim_fr3.config import from_flat, load_params_file

    path = Path(__file__).resolve().parents[2] / "config" / "sim.yaml"
    cfg = from_flat(load_params_file(path))  # raises on unknown or mistyped names
    assert cfg.gains.k_normal_touch < cfg.gains.k_lateral
    with pytest.raises(ValueError, match="unknown sim setting"):
        from_flat({"gains.k_lateralx": 1.0})


def test_sweep_climbs_a_step_and_falls_into_the_socket():
    sim = Simulation(SimConfig(map_name="taskboard_connector", seed=3, base_height=BASE, **IDEAL))
    hole = sim.hole_position()
    start = hole + [-0.02, 0.0, 0.0]
    start[2] = BASE + 0.015
    res = sim.execute(
        TouchTarget(
            start,
            DOWN,
            0.02,
            0.015,
            4.0,
            sweep=SweepSpec([[hole[0], hole[1], start[2]]], 3.0, 0.0005, 0.002),
        )
    )
    assert res.status == CONTACT, res.reason
    h = res.samples[:, 2] - BASE
    assert np.any(np.abs(h) < 0.1e-3)  # slid on the panel
    assert np.sum(np.abs(h - 0.005) < 0.1e-3) >= 5  # climbed the 5 mm collar and slid on it
    assert res.dropped and h[-1] < 0.005 - 0.0018  # then fell into the (grown) socket
