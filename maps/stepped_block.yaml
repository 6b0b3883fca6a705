format: touch_map/1
name: stepped_block
description: 'synthetic stepped block: panel, plate (+3 mm), step (+6 mm), round boss (+9 mm) and a 4
  mm hole (bottom +1.5 mm) off the map centre'
source: 'Synthetic (touch_localizer.mapping.synthetic.stepped_block): a test part with more faces than the
  audio socket; plate 30 x 24 mm, step 15 x 15 mm, boss 8 mm diameter at (-8, -5) mm, hole 4 mm diameter
  at (7, 5) mm.'
resolution: 0.0001
origin: [-0.01995, -0.01995]
labels_file: stepped_block.labels.npy
tip_radius: 0.0005
height_tolerance: 0.0003
regions:
- {label: 0, name: panel, height: 0.0}
- {label: 1, name: plate, height: 0.003}
- {label: 2, name: step, height: 0.006}
- {label: 3, name: boss, height: 0.009}
- {label: 4, name: hole, height: 0.0015, goal: true}
outside: 0
