format: touch_map/1
name: audio_socket
description: '3.5 mm audio socket: 20 mm round housing 8 mm above the panel, 3.5 mm hole 6 mm deep at
  its centre (the goal)'
source: 'Paper (Nemec et al. 2025, Sec. 4): housing 20 mm diameter, hole 3.5 mm; heights assumed: panel
  0, housing top +8 mm, hole bottom +2 mm (6 mm deep). 4 x 4 cm search area at 0.1 mm = 400 x 400 cells
  centred on the hole.'
resolution: 0.0001
origin: [-0.01995, -0.01995]
labels_file: audio_socket.labels.npy
tip_radius: 0.0005
height_tolerance: 0.0003
regions:
- {label: 0, name: panel, height: 0.0}
- {label: 1, name: housing, height: 0.008}
- {label: 2, name: hole, height: 0.002, goal: true}
outside: 0
