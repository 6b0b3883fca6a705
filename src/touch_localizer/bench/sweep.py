"""Parameter sweeps for ``touch-bench --sweep PARAM=V1,V2,...``: a grid of benchmark rows.

PARAM is either a method parameter of one ``--methods`` row, ``ROW.KEY`` as in ``--param``,
or one of the oracle's error knobs (:data:`KNOB_NAMES`), which applies to every row. Several
``--sweep`` options make a grid: each row gets one table row per combination of the sweeps
that concern it (a method not named by a sweep is not repeated for another method's values).
Every combination runs the same trials (the same seeds), so rows are paired comparisons.
"""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import yaml

from touch_localizer.bench.parallel import BenchRow
from touch_localizer.bench.runner import OracleKnobs

#: OracleKnobs fields a sweep may set (numbers; ``oracle_map`` is a map, ``true_yaw`` is
#: given in degrees by the CLI's --true-yaw and stays there).
KNOB_NAMES = (
    "displacement_scale",
    "position_noise",
    "height_noise",
    "perturb_edges",
    "perturb_heights",
)


@dataclasses.dataclass(frozen=True)
class Sweep:
    name: str  # "ROW.KEY" or a knob name
    values: tuple

    @property
    def row(self) -> str | None:
        """The --methods row this sweep belongs to (None: a knob, every row)."""
        return self.name.partition(".")[0] if "." in self.name else None

    @property
    def key(self) -> str:
        return self.name.partition(".")[2] if self.row else self.name


def parse_sweeps(items: list, rows: list, params: dict) -> list:
    """``--sweep`` options -> [Sweep]; a clear ValueError for a malformed or clashing one."""
    sweeps = []
    for item in items:
        name, sep, values = item.partition("=")
        name = name.strip()
        vals = tuple(yaml.safe_load(v) for v in values.split(",") if v.strip())
        if not sep or not name or not vals:
            raise ValueError(f"--sweep {item!r}: expected PARAM=V1,V2,...")
        s = Sweep(name, vals)
        if s.row is None and name not in KNOB_NAMES:
            raise ValueError(
                f"--sweep {item!r}: PARAM is ROW.KEY (a --methods row) or an oracle knob "
                f"({', '.join(KNOB_NAMES)})"
            )
        if s.row is not None and (s.row not in rows or not s.key):
            raise ValueError(
                f"--sweep {item!r}: row {s.row!r} is not in --methods ({', '.join(rows)})"
            )
        if s.row is not None and s.key in params.get(s.row, {}):
            raise ValueError(f"--sweep {item!r}: {name} is also given by --param")
        if len(set(map(repr, vals))) != len(vals):
            raise ValueError(f"--sweep {item!r}: repeated value")
        if any(t.name == name for t in sweeps):
            raise ValueError(f"--sweep {item!r}: {name} is swept twice")
        sweeps.append(s)
    return sweeps


def expand_rows(kind: dict, params: dict, knobs: OracleKnobs, sweeps: list) -> tuple:
    """(rows, grid): rows {label: BenchRow} for every row and combination; grid {label:
    {"row": --methods row, "values": {PARAM: value}}} says which combination a label is."""
    rows, grid = {}, {}
    for m, method in kind.items():
        mine = [s for s in sweeps if s.row in (None, m)]
        for combo in itertools.product(*(s.values for s in mine)):
            p, k = dict(params[m]), {}
            for s, v in zip(mine, combo, strict=True):
                (p if s.row else k)[s.key] = v
            label = (
                m
                if not mine
                else f"{m}[{','.join(f'{s.key}={v}' for s, v in zip(mine, combo, strict=True))}]"
            )
            rows[label] = BenchRow(method, p, dataclasses.replace(knobs, **k))
            grid[label] = {
                "row": m,
                "values": {s.name: v for s, v in zip(mine, combo, strict=True)},
            }
    return rows, grid


def sweep_table(summary: dict, grid: dict) -> dict:
    """{label: row, values, success_rate, touches_mean, touches_p95} for the JSON and plot."""
    out = {}
    for label, g in grid.items():
        s = summary[label]
        t = [r["touches"] for r in s["per_trial"]]
        out[label] = dict(
            g,
            success_rate=s["success_rate"],
            touches_mean=s["touches_mean"],
            touches_p95=float(np.percentile(t, 95)),
        )
    return out


def _numeric(values) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def plot_sweep(table: dict, sweeps: list, map_name: str, path: Path) -> Path:
    """One panel per swept PARAM: touches mean (solid) and p95 (dashed) against its values,
    one line per row and combination of the other sweeps."""
    import matplotlib  # heavy optional dependency (about 0.5 s): only when a sweep is plotted

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(sweeps), figsize=(5.2 * len(sweeps), 4.0), squeeze=False)
    for ax, s in zip(axes[0], sweeps, strict=True):
        numeric = _numeric(s.values)
        x_of = {repr(v): (v if numeric else i) for i, v in enumerate(s.values)}
        series = {}  # (row, other values) -> [(x, mean, p95)]
        for entry in table.values():
            vals = entry["values"]
            if s.name not in vals:
                continue
            others = ",".join(f"{k}={v}" for k, v in vals.items() if k != s.name)
            key = entry["row"] + (f" [{others}]" if others else "")
            x = x_of[repr(vals[s.name])]
            series.setdefault(key, []).append((x, entry["touches_mean"], entry["touches_p95"]))
        for key, pts in series.items():
            x, mean, p95 = np.array(sorted(pts)).T
            (line,) = ax.plot(x, mean, "o-", label=f"{key} mean")
            ax.plot(x, p95, "s--", color=line.get_color(), label=f"{key} p95")
        if numeric:
            pos = [v for v in s.values if v > 0]
            if len(pos) == len(s.values) and max(pos) / min(pos) >= 20:
                ax.set_xscale("log")
        else:
            ax.set_xticks(range(len(s.values)), [str(v) for v in s.values])
        ax.set_xlabel(s.name)
        ax.set_ylabel("touches per trial")
        ax.grid(alpha=0.3)
        # below the panel: the lines of a sweep often overlap and fill the axes
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2)
    fig.suptitle(f"{map_name}: touches against the swept parameters")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
