"""Building region maps: ray-casting a mesh (touch-map build) and synthetic test parts."""
