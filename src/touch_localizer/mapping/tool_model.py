"""Maps for an inserted tool (a pin, a probe) instead of a small spherical probe tip.

The paper's goal S_g is every first-touch position from which the inserted tool goes in
(Sec. 4.1: the pin itself is inserted; Sec. 4.3: "plug as a point, hole grown by the plug
radius plus the insertion tolerance"). This module derives that set from the geometry of the
tool and of the surface (maps/README.md, "Tool models"):

1. Tool: a cylinder of radius ``radius`` whose end is either chamfered (45 degrees, radial
   width ``chamfer``) or rounded (edge radius ``rounding``; ``rounding == radius`` is a
   hemispherical end). Its lower profile ``b(rho)`` is how far above the tip face the tool's
   surface is at distance ``rho`` from its axis.
2. Felt height of the tool axis at ``a``: ``z_f(a) = max_x h(x) - b(|x - a|)``, the height
   of the tip face when the tool, lowered along the axis, first touches the bare surface
   ``h`` (chamfers and clearance of the bore are in ``h``).
3. Lateral compliance (paper, Sec. 4: low stiffness in the impedance law): pressed down, the
   tool slides sideways wherever the contact is inclined more than the friction angle, i.e.
   where the felt surface's slope ``|grad z_f|`` exceeds the friction coefficient ``mu``. It
   slides down the steepest descent of ``z_f`` until the slope falls below ``mu``.
4. The tool is inserted from ``a`` when that descent ends where the tool reaches the goal
   face (``z_f`` within the height tolerance of the hole bottom). Every other position reads
   the region of the height where its descent ends.

The result is a map of tool-axis positions (configuration space): ``tip_radius`` 0, the
labels already say what the tool feels, and ``goal_grown_by`` records how far the capture
region reaches beyond the bare bore.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from touch_localizer.core.region_map import RegionMap

#: Height quantum (m) for the felt-height computation: a level set per distinct height.
HEIGHT_QUANTUM = 2e-5

#: Neighbour offsets [drow, dcol] of the steepest-descent step (8-connected).
_NEIGHBOURS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])


@dataclass(frozen=True)
class PinTool:
    """A cylindrical tool with a chamfered or rounded end (lengths in m)."""

    radius: float
    chamfer: float = 0.0  # radial width of a 45 degree tip chamfer
    rounding: float = 0.0  # radius of the tip edge rounding (radius: hemispherical end)
    friction: float = 0.3  # Coulomb coefficient at the contacts

    def __post_init__(self):
        for key in ("radius", "chamfer", "rounding", "friction"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"tool {key} must be a finite number >= 0, got {v!r}")
        if self.radius <= 0:
            raise ValueError(f"tool radius must be > 0 m, got {self.radius}")
        if self.chamfer and self.rounding:
            raise ValueError("give the tool a tip chamfer or a rounding, not both")
        if max(self.chamfer, self.rounding) > self.radius:
            raise ValueError(
                f"tip chamfer/rounding ({max(self.chamfer, self.rounding)} m) exceeds the "
                f"tool radius ({self.radius} m)"
            )

    def lower_profile(self, rho: np.ndarray) -> np.ndarray:
        """b(rho) m: the tool's surface above its tip face at distance rho (inf beyond)."""
        rho = np.asarray(rho, dtype=float)
        r, c, q = self.radius, self.chamfer, self.rounding
        b = np.zeros_like(rho)
        if c:
            b = np.maximum(rho - (r - c), 0.0)  # 45 degrees: rises as fast as it widens
        elif q:
            u = np.clip(rho - (r - q), 0.0, q)
            b = q - np.sqrt(q * q - u * u)
        return np.where(rho <= r + 1e-12, b, np.inf)

    def describe(self) -> str:
        tip = (
            f"45 deg tip chamfer {self.chamfer * 1e3:g} mm"
            if self.chamfer
            else (f"tip rounding {self.rounding * 1e3:g} mm" if self.rounding else "flat tip")
        )
        return f"pin radius {self.radius * 1e3:g} mm, {tip}, friction {self.friction:g}"


def parse_tool(spec: str) -> PinTool:
    """``pin:radius=R,chamfer=C`` (or ``rounding=Q``, ``friction=MU``; lengths in m)."""
    kind, _, rest = str(spec).partition(":")
    if kind != "pin":
        raise ValueError(f"tool {spec!r}: the only tool kind is 'pin' (pin:radius=R,chamfer=C)")
    values = {}
    for item in filter(None, rest.split(",")):
        key, eq, val = item.partition("=")
        if not eq or key not in ("radius", "chamfer", "rounding", "friction"):
            raise ValueError(
                f"tool {spec!r}: bad item {item!r}; keys are radius, chamfer, rounding, friction"
            )
        try:
            values[key] = float(val)
        except ValueError:
            raise ValueError(f"tool {spec!r}: {key} must be a number, got {val!r}") from None
    if "radius" not in values:
        raise ValueError(f"tool {spec!r}: radius is required")
    return PinTool(**values)


def tool_from_dict(d: dict) -> PinTool:
    """The YAML form: ``{kind: pin, radius: R, chamfer: C}`` (keys as :func:`parse_tool`)."""
    d = dict(d)
    if d.pop("kind", "pin") != "pin":
        raise ValueError("tool kind must be 'pin'")
    unknown = set(d) - {"radius", "chamfer", "rounding", "friction"}
    if unknown:
        raise ValueError(f"unknown tool keys: {', '.join(sorted(unknown))}")
    return PinTool(**{k: float(v) for k, v in d.items()})


def felt_heights(heights: np.ndarray, resolution: float, tool: PinTool, cval: float):
    """(H, W) z_f: tip-face height of the tool axis at each cell (module docstring, step 2).

    Computed per height level: z_f(a) = max_k [h_k - b(dist(a, {h >= h_k}))] (b grows with
    rho), one Euclidean distance transform per distinct quantised height. Off the grid the
    surface is ``cval`` (the outside region's height).
    """
    pad = int(math.ceil(tool.radius / resolution)) + 1
    h = np.pad(np.where(np.isfinite(heights), heights, cval), pad, constant_values=cval)
    q = np.round(h / HEIGHT_QUANTUM).astype(np.int64)
    out = np.full(h.shape, -np.inf)
    for level in np.unique(q):
        dist = ndimage.distance_transform_edt(q < level, sampling=resolution)
        out = np.maximum(out, level * HEIGHT_QUANTUM - tool.lower_profile(dist))
    return out[pad:-pad, pad:-pad]


def descent_ends(zf: np.ndarray, resolution: float, friction: float) -> np.ndarray:
    """(H, W) flat index of the cell where the tool comes to rest from each cell (step 3).

    Each cell steps to its steepest-descent neighbour when that slope exceeds ``friction``;
    pointer doubling follows the chains to their ends (vectorised, log2(H W) passes).
    """
    h, w = zf.shape
    padded = np.pad(zf, 1, constant_values=np.inf)  # never slide off the grid
    rows, cols = np.indices((h, w))
    best = np.zeros((h, w))
    nxt = np.arange(h * w).reshape(h, w)
    for dr, dc in _NEIGHBOURS:
        slope = (zf - padded[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w]) / (
            resolution * math.hypot(dr, dc)
        )
        take = (slope > friction) & (slope > best)
        best = np.where(take, slope, best)
        nxt = np.where(take, (rows + dr) * w + (cols + dc), nxt)
    end = nxt.ravel()
    for _ in range(int(math.ceil(math.log2(h * w))) + 1):
        end = end[end]
    return end.reshape(h, w)


def tool_space_map(
    bare: RegionMap,
    heights: np.ndarray,
    tool: PinTool,
    *,
    name: str,
    description: str = "",
    source: str = "",
) -> RegionMap:
    """The map of tool-axis positions for ``tool`` on the surface ``heights`` (module doc).

    ``bare`` gives the grid, regions, goal and outside of the bare surface; ``heights``
    (H, W) m is that surface with its chamfers (NaN: no surface, reads as outside).
    """
    if heights.shape != bare.shape:
        raise ValueError(f"heights {heights.shape} do not match the map's grid {bare.shape}")
    zh = np.asarray(bare.region_heights, dtype=float)
    out_h = float(zh[bare.outside_label])
    zf = felt_heights(heights, bare.resolution, tool, out_h)
    end = descent_ends(zf, bare.resolution, tool.friction).ravel()
    z_end = zf.ravel()[end].reshape(zf.shape)
    goal_h = float(zh[bare.goal_label])
    # the goal's height is unique (maps/README.md, "Regions"), so reaching it means inserted
    captured = np.abs(z_end - goal_h) <= bare.height_tolerance
    gap = np.abs(z_end[..., None] - zh[None, None, :])
    gap[..., bare.goal_label] = np.inf  # a tool that does not go in reads the nearest other face
    labels = np.argmin(gap, axis=-1)
    labels[captured] = bare.goal_label
    if not captured.any():
        raise ValueError("the tool enters the goal from no position (is it wider than the bore?)")
    bore_r = math.sqrt(float((bare.labels == bare.goal_label).sum()) / math.pi) * bare.resolution
    capture_r = math.sqrt(float(captured.sum()) / math.pi) * bare.resolution
    return RegionMap(
        name=name,
        labels=labels.astype(bare.labels.dtype),
        resolution=bare.resolution,
        origin=bare.origin,
        region_names=bare.region_names,
        region_heights=bare.region_heights,
        goal_label=bare.goal_label,
        outside_label=bare.outside_label,
        tip_radius=0.0,
        height_tolerance=bare.height_tolerance,
        description=description or bare.description,
        source=source or f"{bare.source} Tool-space map for {tool.describe()}.",
        goal_grown_by=round(max(capture_r - bore_r, 0.0), 7),
    )


def capture_radius(region_map: RegionMap) -> float:
    """m: radius of the disk with the goal's area (the tool's capture radius for a round bore)."""
    n = float((region_map.labels == region_map.goal_label).sum())
    return math.sqrt(n / math.pi) * region_map.resolution
