"""The ROS-free core: region maps and their file format, the felt map, frames and trials.

Imports nothing from the other layers (docs/ARCHITECTURE.md, "Layers")."""
