"""Analytic maps shipped in maps/ (drawn from stated dimensions, not from CAD).

Each builder returns a :class:`RegionMap`; ``touch-map synth NAME --out FILE`` writes one.
The descriptions and sources say where every dimension comes from.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.core.region_map import RegionMap


def _grid(size: float, resolution: float):
    """Cell-centre coordinates of a square grid of side ``size`` m centred on the origin."""
    n = int(round(size / resolution))
    origin = -0.5 * size + 0.5 * resolution
    c = origin + resolution * np.arange(n)
    x, y = np.meshgrid(c, c)  # x varies along columns, y along rows
    return x, y, np.array([origin, origin])


def audio_socket(resolution: float = 1e-4, size: float = 0.04) -> RegionMap:
    """The paper's audio socket: a 20 mm round housing with a 3.5 mm hole, on a flat panel."""
    x, y, origin = _grid(size, resolution)
    r = np.hypot(x, y)
    labels = np.zeros(x.shape, dtype=np.uint8)  # 0 panel (also outside)
    labels[r <= 0.010] = 1  # housing, 20 mm diameter
    labels[r <= 0.00175] = 2  # hole, 3.5 mm diameter
    return RegionMap(
        name="audio_socket",
        description="3.5 mm audio socket: 20 mm round housing 8 mm above the panel, "
        "3.5 mm hole 6 mm deep at its centre (the goal)",
        source="Paper (Nemec et al. 2025, Sec. 4): housing 20 mm diameter, hole 3.5 mm; "
        "heights assumed: panel 0, housing top +8 mm, hole bottom +2 mm (6 mm deep). "
        "4 x 4 cm search area at 0.1 mm = 400 x 400 cells centred on the hole.",
        labels=labels,
        resolution=resolution,
        origin=origin,
        region_names=("panel", "housing", "hole"),
        region_heights=(0.0, 0.008, 0.002),
        goal_label=2,
        outside_label=0,
        tip_radius=0.0005,
        height_tolerance=0.0003,
    )


def stepped_block(resolution: float = 1e-4, size: float = 0.04) -> RegionMap:
    """A synthetic part with five faces at distinct heights and an off-centre 4 mm hole."""
    x, y, origin = _grid(size, resolution)
    labels = np.zeros(x.shape, dtype=np.uint8)  # 0 panel
    labels[(np.abs(x) <= 0.015) & (np.abs(y) <= 0.012)] = 1  # plate +3 mm
    labels[(x >= -0.015) & (x <= 0.0) & (y >= -0.012) & (y <= 0.003)] = 2  # step +6 mm
    labels[np.hypot(x + 0.008, y + 0.005) <= 0.004] = 3  # boss +9 mm
    labels[np.hypot(x - 0.007, y - 0.005) <= 0.002] = 4  # hole, 4 mm
    return RegionMap(
        name="stepped_block",
        description="synthetic stepped block: panel, plate (+3 mm), step (+6 mm), round boss "
        "(+9 mm) and a 4 mm hole (bottom +1.5 mm) off the map centre",
        source="Synthetic (touch_localizer.mapping.synthetic.stepped_block): a test part with "
        "more faces than the audio socket; plate 30 x 24 mm, step 15 x 15 mm, boss "
        "8 mm diameter at (-8, -5) mm, hole 4 mm diameter at (7, 5) mm.",
        labels=labels,
        resolution=resolution,
        origin=origin,
        region_names=("panel", "plate", "step", "boss", "hole"),
        region_heights=(0.0, 0.003, 0.006, 0.009, 0.0015),
        goal_label=4,
        outside_label=0,
        tip_radius=0.0005,
        height_tolerance=0.0003,
    )


def taskboard_connector(resolution: float = 2e-4, size: float = 0.08) -> RegionMap:
    """A Task Board style connector socket, plug modelled as a point (paper, Sec. 4.3).

    The goal is the 4 mm socket bore grown by the plug radius (4 mm) plus the insertion
    tolerance (2 mm): the plug's centre anywhere within 8 mm of the socket axis slides in.
    """
    x, y, origin = _grid(size, resolution)
    labels = np.zeros(x.shape, dtype=np.uint8)  # 0 panel
    labels[y >= 0.022] = 1  # board edge strip +1.5 mm
    labels[np.hypot(x + 0.025, y + 0.012) <= 0.00625] = 2  # neighbouring port cap +3 mm
    labels[np.hypot(x - 0.006, y - 0.004) <= 0.014] = 3  # socket collar +5 mm
    grow = 0.004 + 0.002
    labels[np.hypot(x - 0.006, y - 0.004) <= 0.002 + grow] = 4  # socket (grown goal)
    return RegionMap(
        name="taskboard_connector",
        description="connector socket for the continuous spiral: 28 mm collar (+5 mm) around a "
        "4 mm socket whose goal is grown by plug radius 4 mm + tolerance 2 mm; a "
        "12.5 mm port cap (+3 mm) and a board strip (+1.5 mm) nearby",
        source="Synthetic, after the paper's Task Board connector experiment (Sec. 4.3, Fig. 14): "
        "plug = point, goal radius = 2 mm bore + 4 mm plug radius + 2 mm tolerance "
        "(goal_grown_by). Collar, cap (12.5 mm, as the Task Board's port holes) and strip "
        "dimensions are assumptions; the real connector's CAD is not available. "
        "80 x 80 mm at 0.2 mm = 400 x 400; tip_radius 0 (point plug).",
        labels=labels,
        resolution=resolution,
        origin=origin,
        region_names=("panel", "strip", "cap", "collar", "socket"),
        region_heights=(0.0, 0.0015, 0.003, 0.005, -0.004),
        goal_label=4,
        outside_label=0,
        tip_radius=0.0,
        height_tolerance=0.0003,
        goal_grown_by=grow,
    )


def random_map(seed: int, tip_cells: float = 0.0, resolution: float = 1e-3) -> RegionMap:
    """A small random map for property tests: 2-4 regions drawn as random rectangles on a
    10..31 x 10..31 grid, the goal (last label) at least a 3 x 3 block, distinct heights."""
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(10, 32, size=2))
    n = int(rng.integers(2, 5))
    labels = np.zeros((h, w), np.uint8)
    for lab in range(1, n):
        for _ in range(int(rng.integers(1, 4))):
            i0, j0 = rng.integers(0, [h - 2, w - 2])
            di, dj = rng.integers(2, [max(3, h // 2), max(3, w // 2)])
            labels[i0 : i0 + di, j0 : j0 + dj] = lab
    gi, gj = rng.integers(0, [h - 3, w - 3])
    labels[gi : gi + 3, gj : gj + 3] = n - 1
    heights = rng.permutation(np.cumsum(rng.uniform(0.002, 0.006, size=n)) - 0.006)
    return RegionMap(
        name=f"random{seed}",
        labels=labels,
        resolution=resolution,
        origin=[0.0, 0.0],
        region_names=[f"r{k}" for k in range(n)],
        region_heights=heights,
        goal_label=n - 1,
        outside_label=0,
        tip_radius=tip_cells * resolution,
        height_tolerance=3e-4,
        description="random test map",
        source="synthetic_maps.random_map",
    )


BUILDERS = {
    "audio_socket": audio_socket,
    "stepped_block": stepped_block,
    "taskboard_connector": taskboard_connector,
}
