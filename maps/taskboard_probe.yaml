format: touch_map/1
name: taskboard_probe
description: 'Task Board (TBv2023) probe holder seen along its bore (insertion along +x of the CAD): front
  wall (+40 mm), base lip (+50 mm), bore bottom (+2 mm, goal, 4 mm felt) for an 8.5 mm probe with a rounded
  end'
source: 'Built from the Task Board probe holder CAD probe_holder_tbv2023.stl (public Task Board design;
  test data in ../shared/data/taskboard, not shipped) with: touch-map build <dir>/probe_holder_tbv2023.stl
  --axis +x --units mm --resolution 0.0001 --goal-point -0.002,0.01,0.019 --window -0.01,0.03,-0.039,0.001
  --tip-radius 0.00425. Assumptions: the stowed probe is 8.5 mm in diameter with a rounded end, modelled
  as a 4.25 mm tip, so the felt goal (tip reaches the bore''s back face 38 mm inside the 12.5 mm bore)
  is a 4 mm disk, the paper''s ''4 mm socket hole''. Chamfers are merged into the nearest face. Cells
  with no surface read as ''outside'', 5 mm below the bore bottom (no contact). Map frame: x = CAD +y,
  y = CAD -z, z = CAD -x (frames.frame_for_insertion(''+x'')); with the holder''s CAD axes along the robot''s,
  R = [[0,0,-1],[1,0,0],[0,-1,0]], quaternion (x,y,z,w) = (-0.5,-0.5,0.5,0.5); insertion along the robot''s
  +x axis.'
resolution: 0.0001
origin: [-0.00995, -0.03895]
labels_file: taskboard_probe.labels.npy
tip_radius: 0.00425
height_tolerance: 0.0003
regions:
- {label: 0, name: outside, height: -0.003}
- {label: 1, name: bore_bottom, height: 0.002, goal: true}
- {label: 2, name: front_wall, height: 0.04}
- {label: 3, name: base_lip, height: 0.05}
outside: 0
