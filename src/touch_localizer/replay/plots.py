"""Figures of a recorded search (``touch-replay plot``), drawn like the paper's Figure 3.

For every touch: the map's regions at the object's true placement (when the map is known and
the recording has ground truth), the contact points coloured by the region each one read, the
candidate hole positions (the localizer's belief grid), the estimate and the next move, and the
true hole. Panels go on pages of ``per_page``: no touch is ever left out. Force and pose traces
say which clock their time axis is.

Imports matplotlib at module level: ``touch-replay`` loads this module only for ``plot``.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from touch_localizer.core.frames import map_to_robot, rotation_from_quaternion
from touch_localizer.core.region_map import RegionMap
from touch_localizer.replay.summary import log_clock

matplotlib.use("Agg")  # files only, never a window

MM = 1e3
MARGIN_MM = 2.0
CONTACT_ONSET_N = 0.5  # force traces are drawn from just before the force first exceeds this
REGION_COLOURS = plt.get_cmap("tab10").colors


def region_colours(region_map: RegionMap | None, rows) -> dict[str, tuple]:
    """One colour per region name: the map's order when known, else the order first read."""
    names = list(region_map.region_names) if region_map is not None else []
    for r in rows:
        if r.region and r.region not in names:
            names.append(r.region)
    return {n: REGION_COLOURS[i % len(REGION_COLOURS)] for i, n in enumerate(names)}


def true_placement(rec):
    """(R, t) of the map frame in the robot frame from /ground_truth/object_pose, or None."""
    poses = rec.on("/ground_truth/object_pose")
    if not poses:
        return None
    p = rec.decode(poses[-1]).pose
    q = (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)
    return rotation_from_quaternion(q), np.array([p.position.x, p.position.y, p.position.z])


def true_hole(rec) -> np.ndarray | None:
    holes = rec.on("/ground_truth/hole")
    if not holes:
        return None
    pt = rec.decode(holes[-1]).point
    return np.array([pt.x, pt.y, pt.z])


def map_in_robot_xy(region_map: RegionMap, placement):
    """Robot-frame x, y (mm) of every map cell centre and its label, or None when the map's
    plane is not the robot's x-y plane (its normal along robot x or y: nothing to draw)."""
    R, t = placement
    if abs(R[2, 2]) < 0.9:
        return None
    h, w = region_map.shape
    ii, jj = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    xy = region_map.xy_of_cells(np.stack([ii.ravel(), jj.ravel()], axis=1))
    p = map_to_robot(np.column_stack([xy, np.zeros(len(xy))]), R, t)
    return (p[:, 0] * MM).reshape(h, w), (p[:, 1] * MM).reshape(h, w), region_map.labels


def grid_cells(grid):
    """Candidate cells of a nav_msgs/OccupancyGrid: (values (H, W), extent mm)."""
    w, h, res = grid.info.width, grid.info.height, grid.info.resolution
    ox, oy = grid.info.origin.position.x, grid.info.origin.position.y
    img = np.asarray(grid.data, dtype=float).reshape(h, w)
    extent = [ox * MM, (ox + w * res) * MM, oy * MM, (oy + h * res) * MM]
    return img, extent


def beliefs_per_touch(rec, rows) -> list:
    """The belief grid that follows each touch (None where none was recorded before the next).

    The localizer publishes the grid after a touch's update and may skip one when updates come
    faster than it draws, so grids are matched to touches by log time, never by count."""
    t0 = rec.messages[0].log_time if rec.messages else 0
    contact_ns = [t0 + round(r.t_contact * 1e9) for r in rows] + [float("inf")]
    grids = [(m.log_time, m) for m in rec.on("/touch/belief")]
    out = []
    for k in range(len(rows)):
        after = [m for t, m in grids if contact_ns[k] <= t < contact_ns[k + 1]]
        out.append(rec.decode(after[-1]) if after else None)
    return out


def data_limits(grids, rows, hole) -> tuple[list, list]:
    """Axis limits (mm) that hold every candidate cell, contact, estimate and the true hole."""
    xs, ys = [], []
    for g in grids:
        if g is None:
            continue
        img, (x0, x1, y0, y1) = grid_cells(g)
        rr, cc = np.nonzero(img > 0)
        if rr.size:
            h, w = img.shape
            xs += [x0 + (x1 - x0) * cc.min() / w, x0 + (x1 - x0) * (cc.max() + 1) / w]
            ys += [y0 + (y1 - y0) * rr.min() / h, y0 + (y1 - y0) * (rr.max() + 1) / h]
    pts = [r.contact for r in rows] + [r.estimate for r in rows if len(r.estimate) == 3]
    if hole is not None:
        pts.append(hole)
    for p in pts:
        xs.append(p[0] * MM)
        ys.append(p[1] * MM)
    if not xs:
        return [-20.0, 20.0], [-20.0, 20.0]
    return (
        [min(xs) - MARGIN_MM, max(xs) + MARGIN_MM],
        [min(ys) - MARGIN_MM, max(ys) + MARGIN_MM],
    )


def draw_touch_panel(ax, k, grids, rows, colours, backdrop, hole, limits) -> None:
    """Panel of the state after touch ``k`` (1-based), with its belief grid ``grids[k-1]``."""
    if backdrop is not None:
        X, Y, labels = backdrop
        names = list(colours)
        cmap = ListedColormap([colours[n] for n in names])
        ax.pcolormesh(X, Y, labels, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5, alpha=0.35)
    g = grids[k - 1]
    if g is not None:
        img, extent = grid_cells(g)
        cand = np.ma.masked_equal((img > 0).astype(float), 0)
        ax.imshow(cand, origin="lower", extent=extent, cmap="Greys", vmin=0, vmax=1.4, alpha=0.55)
    done = rows[:k]
    pts = np.array([r.contact for r in done]) * MM
    ax.plot(pts[:, 0], pts[:, 1], "-", color="0.4", lw=0.6)
    for r, p in zip(done, pts, strict=True):
        ax.plot(p[0], p[1], "o", ms=5, mec="k", mew=0.5, color=colours.get(r.region, "w"))
    now = done[-1]
    if len(now.estimate) == 3:
        e = np.asarray(now.estimate) * MM
        ax.plot(e[0], e[1], "x", color="m", ms=8, mew=2)
    if k < len(rows):  # the move the method chose after this touch
        a, b = pts[-1], np.asarray(rows[k].start[:2]) * MM
        ax.annotate("", xy=b, xytext=a[:2], arrowprops={"arrowstyle": "->", "color": "b"})
    if hole is not None:
        ax.plot(hole[0] * MM, hole[1] * MM, "*", color="gold", mec="k", ms=12)
    ax.set_xlim(limits[0])
    ax.set_ylim(limits[1])
    ax.set_aspect("equal")
    missing = "" if g is not None else " (no belief recorded)"
    ax.set_title(f"after touch {k}: read '{now.region or '?'}'{missing}", fontsize=9)
    ax.set_xlabel("robot x (mm)", fontsize=8)
    ax.set_ylabel("robot y (mm)", fontsize=8)
    ax.tick_params(labelsize=7)


def legend_handles(colours) -> list:
    handles = [
        Patch(color=c, alpha=0.6, label=f"region, contact read: {n}") for n, c in colours.items()
    ]
    return handles + [
        Patch(color="0.45", label="candidate hole positions (belief)"),
        Line2D([], [], marker="x", color="m", ls="", mew=2, label="estimate after the touch"),
        Line2D([], [], color="b", label="next move (arrow)"),
        Line2D([], [], marker="*", color="gold", mec="k", ls="", ms=10, label="true hole"),
    ]


def plot_search_regions(
    rec, rows, out: Path, region_map: RegionMap | None = None, per_page: int = 8
) -> list[Path]:
    """One panel per touch, ``per_page`` panels a page; the PNG paths."""
    n = len(rows)
    if n == 0 or per_page < 1:
        return []
    grids = beliefs_per_touch(rec, rows)
    colours = region_colours(region_map, rows)
    placement = true_placement(rec)
    backdrop = None
    if region_map is not None and placement is not None:
        backdrop = map_in_robot_xy(region_map, placement)
    hole = true_hole(rec)
    limits = data_limits(grids, rows, hole)
    pages = [list(range(1, n + 1))[i : i + per_page] for i in range(0, n, per_page)]
    files = []
    for p, touches in enumerate(pages, start=1):
        cols = min(4, len(touches))
        nrows = math.ceil(len(touches) / cols)
        fig, axes = plt.subplots(
            nrows, cols, figsize=(3.4 * cols, 3.7 * nrows + 1.2), squeeze=False
        )
        for ax in axes.ravel()[len(touches) :]:
            ax.set_axis_off()
        for ax, k in zip(axes.ravel(), touches, strict=False):
            draw_touch_panel(ax, k, grids, rows, colours, backdrop, hole, limits)
        where = "map at its true placement" if backdrop is not None else "no map drawn"
        fig.suptitle(
            f"search regions, robot frame ({where}); page {p} of {len(pages)}", fontsize=10
        )
        fig.legend(handles=legend_handles(colours), loc="lower center", ncol=3, fontsize=7)
        fig.tight_layout(rect=(0, 0.12 if nrows == 1 else 0.07, 1, 0.95))
        name = "search_regions.png" if p == 1 else f"search_regions_{p}.png"
        files.append(out / name)
        fig.savefig(files[-1], dpi=110)
        plt.close(fig)
    return files


def plot_force_traces(rec, rows, out: Path, per_page: int = 8) -> list[Path]:
    """One panel per /touch/force_trace (the descent at the control rate), ``per_page`` a page:
    force against the approach with the threshold, the first sample of the run above it that
    triggered, the debounced trigger, and the travel. Touch numbers come from the rows with
    the same target id."""
    traces = [rec.decode(m) for m in rec.on("/touch/force_trace")]
    if not traces or per_page < 1:
        return []
    touch_of = {r.target_id: r.touch for r in rows}
    clock = log_clock(rec)
    pages = [traces[i : i + per_page] for i in range(0, len(traces), per_page)]
    files = []
    for p, page in enumerate(pages, start=1):
        cols = min(4, len(page))
        nrows = math.ceil(len(page) / cols)
        fig, axes = plt.subplots(
            nrows, cols, figsize=(3.6 * cols, 3.0 * nrows + 1.0), squeeze=False
        )
        for ax in axes.ravel()[len(page) :]:
            ax.set_axis_off()
        for ax, tr in zip(axes.ravel(), page, strict=False):
            draw_force_trace(ax, tr, touch_of.get(tr.target_id), clock)
        fig.suptitle(
            f"force during each descent, every control step; page {p} of {len(pages)}",
            fontsize=10,
        )
        fig.legend(handles=force_legend(), loc="lower center", ncol=3, fontsize=7)
        fig.tight_layout(rect=(0, 0.1 if nrows == 1 else 0.06, 1, 0.95))
        name = "force_traces.png" if p == 1 else f"force_traces_{p}.png"
        files.append(out / name)
        fig.savefig(files[-1], dpi=110)
        plt.close(fig)
    return files


def draw_force_trace(ax, tr, touch: int | None, clock: str) -> None:
    t_ms = np.asarray(tr.time, dtype=float) * 1e3
    f = np.asarray(tr.force, dtype=float)
    thr = float(tr.force_threshold)
    ax.plot(t_ms, f, color="k", lw=0.8)
    ax.axhline(thr, color="tab:orange", ls="--", lw=0.8)
    above = f > thr
    if above.any() and above[-1]:  # the run of samples above the threshold that triggered
        below = np.nonzero(~above)[0]
        first = below[-1] + 1 if below.size else 0
        ax.axvline(t_ms[first], color="tab:orange", ls=":", lw=0.8)
        ax.plot(t_ms[-1], f[-1], "o", color="r", ms=5)
        ax.annotate(
            f"trigger {f[-1]:.1f} N\n{t_ms[-1] - t_ms[first]:.0f} ms above {thr:g} N",
            (t_ms[-1], f[-1]),
            xytext=(-6, 8),
            textcoords="offset points",
            ha="right",
            fontsize=7,
            color="r",
        )
    # the contact, not the free descent before it: from just before the first touch of a face
    onset = np.nonzero(np.abs(f) > CONTACT_ONSET_N)[0]
    t_start = t_ms[onset[0]] - 30.0 if onset.size else t_ms[0]
    ax.set_xlim(max(t_ms[0], t_start), t_ms[-1] + 10.0)
    # the impact spike can be tens of N: keep the threshold region readable, say what is cut
    top = max(3.0 * thr, 1.0)
    ax.set_ylim(min(-0.5, float(f.min()) - 0.5), top)
    if f.max() > top:
        ax.text(
            0.02,
            0.96,
            f"peak {f.max():.0f} N (off scale)",
            transform=ax.transAxes,
            fontsize=7,
            va="top",
        )
    travel = ax.twinx()
    travel.plot(t_ms, np.asarray(tr.travel, dtype=float) * MM, color="tab:blue", lw=0.8)
    shown = t_ms >= ax.get_xlim()[0]
    s_mm = np.asarray(tr.travel, dtype=float)[shown] * MM
    travel.set_ylim(s_mm.min() - 0.2, s_mm.max() + 0.2)
    travel.set_ylabel("travel (mm)", fontsize=8, color="tab:blue")
    travel.tick_params(labelsize=7, colors="tab:blue")
    status = {0: "contact", 1: "no contact", 2: "fault"}.get(int(tr.status), "?")
    name = f"touch {touch}" if touch is not None else f"target {tr.target_id}"
    ax.set_title(f"{name}: {status}", fontsize=9)
    ax.set_xlabel(f"ms relative to the Contact's stamp ({clock})", fontsize=8)
    ax.set_ylabel("force against the approach (N)", fontsize=8)
    ax.tick_params(labelsize=7)


def force_legend() -> list:
    return [
        Line2D([], [], color="k", label="force, every control step (1 ms)"),
        Line2D([], [], color="tab:orange", ls="--", label="force threshold"),
        Line2D([], [], color="tab:orange", ls=":", label="first sample above it (debounce starts)"),
        Line2D([], [], marker="o", color="r", ls="", label="trigger (the Contact's force)"),
        Line2D([], [], color="tab:blue", label="tip travel along the approach (right axis)"),
    ]
