# sim_node settings (a ROS 2 params file; touch-sim-bench reads it too).
# Units: m, s, N, rad. Grouped settings are nested (gains.k_lateral, ...).
# Defaults in code match this file; see src/touch_sim_fr3/{controller,touch_robot,scene,error_knobs,robot_profile}.py.
sim_node:
  ros__parameters:
    map_name: "audio_socket"
    # fr3: the FR3's wrench estimate, compliant contact, reflex, repeatability and calibration
    # (the fr3 group below; numbers and sources in docs/fr3-profile.md); ideal: exact sensing
    # and kinematics, a stiff contact, no reflex (tests that need exactness pin it)
    robot_profile: "fr3"
    tip_radius: 0.0
    probe_length: 0.1
    normal_axis: "+z"
    guess: [0.5, 0.0, 0.07]
    base_height: 0.05
    yaw: 0.0
    seed: 0
    trial: 0
    initial_error: 0.0
    real_time_factor: 0.0
    render: false
    render_dir: "sim_render"
    render_every: 1
    gains:
      k_lateral: 20000.0
      k_normal_stiff: 6000.0
      k_normal_touch: 400.0
      k_rot: 300.0
      damping_ratio: 1.0
      k_i_per_s: 5.0
      i_force_max: 6.0
      i_torque_max: 1.0
      k_null: 20.0
      null_lambda: 1.0e-08
      null_every: 5
      friction_ff: 0.9
      friction_eps: 0.2
      friction_vel_eps: 0.002
      friction_vel_source: "measured"
    motion:
      move_speed: 0.25
      min_move_time: 0.15
      # (the executor's defaults are a real robot's: MotionConfig; the sim's moves and their
      # sources: docs/fr3-profile.md, "Moves")
      move_acceleration: 5.0
      move_jerk: 400.0
      settle_time: 0.1
      settle_tolerance: 5.0e-05
      settle_hold: 0.01
      tare_time: 0.01
      debounce_time: 0.01
      contact_onset_force: 1.0
      stiffen_time: 0.05
      retract_speed: 0.15
      retract_lift: 0.001
      end_of_travel_wait: 0.2
      free_travel_acceleration: 2.0
      free_travel_settle: 0.001
      free_travel_stiff: false
      travel_overshoot: 0.002
      max_tracking_error: 0.02
      max_move_force: 30.0
      retract_tolerance: 0.0005
      retract_check_time: 0.3
      max_speed: 0.1
      max_travel_limit: 0.2
      max_force_threshold: 50.0
      sweep_speed: 0.01
      sweep_force_gain: 10.0
      sweep_drop_window: 0.002
      sweep_climb_lag: 0.0004
      sweep_climb_done_lag: 0.0001
      sweep_climb_speed: 0.01
      sweep_climb_time_max: 5.0
    scene:
      dt: 0.001
      object_depth: 0.03
      outside_margin: 0.1
      plate_half: 0.0
      visual_meshes: false
      tip_friction: 0.4
    fr3:
      reflex_threshold: 40.0
      wrench_bias: 2.0
      wrench_noise: 0.03
      wrench_cutoff: 30.0
      contact_stiffness: 300000.0
      contact_damping: 0.15
      repeatability: 0.0001
      tip_offset_error: 5.0e-05
      base_error: 5.0e-05
      seed: 0
    errors:
      displacement_scale: 1.0
      lateral_noise: 0.0
      height_noise: 0.0
      object_scale: 1.0
      region_height_noise: 0.0
      seed: 0
    # a real robot's set-up mistakes, played by the low-level mode (interface:=<preset>) only
    # (src/touch_sim_fr3/setup_errors.py; docs/real-robot.md, "When the set-up is wrong")
    # (the arrays wrench_rotation and tip_offset_error default to []: set them with -p)
    setup:
      wrench_sign_flip: false
      wrench_drift: 0.0
