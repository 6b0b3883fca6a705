format: touch_map/1
name: taskboard_connector
description: 'connector socket for the continuous spiral: 28 mm collar (+5 mm) around a 4 mm socket whose
  goal is grown by plug radius 4 mm + tolerance 2 mm; a 12.5 mm port cap (+3 mm) and a board strip (+1.5
  mm) nearby'
source: 'Synthetic, after the paper''s Task Board connector experiment (Sec. 4.3, Fig. 14): plug = point,
  goal radius = 2 mm bore + 4 mm plug radius + 2 mm tolerance (goal_grown_by). Collar, cap (12.5 mm, as
  the Task Board''s port holes) and strip dimensions are assumptions; the real connector''s CAD is not
  available. 80 x 80 mm at 0.2 mm = 400 x 400; tip_radius 0 (point plug).'
resolution: 0.0002
origin: [-0.0399, -0.0399]
labels_file: taskboard_connector.labels.npy
tip_radius: 0.0
height_tolerance: 0.0003
regions:
- {label: 0, name: panel, height: 0.0}
- {label: 1, name: strip, height: 0.0015}
- {label: 2, name: cap, height: 0.003}
- {label: 3, name: collar, height: 0.005}
- {label: 4, name: socket, height: -0.004, goal: true}
outside: 0
goal_grown_by: 0.006
