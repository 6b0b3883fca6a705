format: touch_map/1
name: taskboard_probe_pin
description: 'Task Board probe holder as the 8.5 mm probe feels it: goal = probe-axis positions from which
  the probe slides to the bore''s back face under lateral compliance'
source: 'Tool-space map (touch_localizer.mapping.tool_maps.taskboard_probe_pin) of the Task Board probe
  holder CAD probe_holder_tbv2023.stl (public Task Board design; not shipped), built like taskboard_probe
  (touch-map build --axis +x --units mm --resolution 0.0001 --goal-point -0.002,0.01,0.019 --window -0.01,0.03,-0.039,0.001)
  with --tool pin:radius=0.00425,rounding=0.00425,friction=0.3. Assumed, as for taskboard_probe: the stowed
  probe is 8.5 mm in diameter with a hemispherical end. The goal is every probe-axis position from which
  the probe, pressed along the bore with lateral compliance, slides down to the bore''s back face (the
  CAD''s 12.5 mm bore and its chamfers; maps/README.md, ''Tool models''). Map frame as taskboard_probe:
  x = CAD +y, y = CAD -z, z = CAD -x; quaternion (x,y,z,w) = (-0.5,-0.5,0.5,0.5).'
resolution: 0.0001
origin: [-0.00995, -0.03895]
labels_file: taskboard_probe_pin.labels.npy
tip_radius: 0.0
height_tolerance: 0.0003
regions:
- {label: 0, name: outside, height: -0.003}
- {label: 1, name: bore_bottom, height: 0.002, goal: true}
- {label: 2, name: front_wall, height: 0.04}
- {label: 3, name: base_lip, height: 0.05}
outside: 0
