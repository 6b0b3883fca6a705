"""Information-gain touch selection (docs/ARCHITECTURE.md, "Unknown yaw and infogain"):
the method, its planner, hypothesis stack, belief, outcomes, scoring and stopping rule."""
