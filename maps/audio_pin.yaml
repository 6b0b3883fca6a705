format: touch_map/1
name: audio_pin
description: 'audio socket as the 3.5 mm pin feels it: goal = pin-axis positions from which the pin slides
  into the chamfered 3.7 mm bore under lateral compliance'
source: 'Tool-space map (touch_localizer.mapping.tool_maps.audio_pin) of the audio_socket surface (paper
  Sec. 4.1: 20 mm housing, 3.5 mm socket; heights assumed: panel 0, housing +8 mm, bore bottom +2 mm)
  for the inserted pin. Assumed: the pin is a 3.5 mm plug (radius 1.75 mm) whose nose is a 1 mm x 45 deg
  chamfer (a 3.5 mm plug tip narrows to about 1.5 mm); the socket entry is a 3.7 mm bore (radial clearance
  0.1 mm, the smallest the 0.1 mm grid resolves) with a 0.5 mm x 45 deg chamfer (a common default edge
  break on moulded and turned parts); friction 0.3 (metal on plastic). The goal is every pin-axis position
  from which the pin, pressed down with lateral compliance, slides into the bore (maps/README.md, ''Tool
  models''); other cells read the face where the pin comes to rest. tip_radius 0: the labels are already
  what the pin feels.'
resolution: 0.0001
origin: [-0.01995, -0.01995]
labels_file: audio_pin.labels.npy
tip_radius: 0.0
height_tolerance: 0.0003
regions:
- {label: 0, name: panel, height: 0.0}
- {label: 1, name: housing, height: 0.008}
- {label: 2, name: hole, height: 0.002, goal: true}
outside: 0
