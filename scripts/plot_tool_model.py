"""Draw the tool-model figure of maps/README.md ("Tool models"): docs/tool_model.png.

python scripts/plot_tool_model.py [--out docs/tool_model.png]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from touch_localizer.core.region_map import load_map  # noqa: E402
from touch_localizer.mapping.synthetic import audio_socket  # noqa: E402
from touch_localizer.mapping.tool_maps import (  # noqa: E402
    AUDIO_BORE_CHAMFER,
    AUDIO_BORE_RADIUS,
    AUDIO_PIN,
    audio_pin,
    audio_socket_heights,
)
from touch_localizer.mapping.tool_model import PinTool, felt_heights  # noqa: E402

SEARCH_POINTS = 200 * 200  # the paper's random search: 0.2 mm grid over 4 x 4 cm


def expected_random(m) -> float:
    """Random search without repeats needs N / (n_goal + 1) draws on average."""
    n_goal = (m.labels == m.goal_label).sum() * (m.resolution / 0.0002) ** 2
    return SEARCH_POINTS / (n_goal + 1)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--out", type=Path, default=Path("docs/tool_model.png"))
    args = p.parse_args()
    bare = audio_socket()
    h = audio_socket_heights(bare, AUDIO_BORE_RADIUS, AUDIO_BORE_CHAMFER)
    zf = felt_heights(h, bare.resolution, AUDIO_PIN, 0.0)
    pin = load_map("audio_pin")
    row = bare.shape[0] // 2
    x = (bare.origin[0] + bare.resolution * np.arange(bare.shape[1])) * 1e3
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))

    a = ax[0]
    a.plot(x, h[row] * 1e3, "k", lw=1.5, label="bare surface (bore 3.7 mm, 0.5 mm chamfer)")
    a.plot(x, zf[row] * 1e3, "C0", lw=1.2, label="pin tip face at first contact, z_f")
    cap = pin.labels[row] == pin.goal_label
    a.fill_between(x, 0, 9, where=cap, color="C2", alpha=0.25, label="goal: pin slides in")
    r, c = AUDIO_PIN.radius * 1e3, AUDIO_PIN.chamfer * 1e3
    for e, col in [(1.4, "C2"), (2.6, "C3")]:
        z0 = float(np.interp(e, x, zf[row] * 1e3))
        xs = np.array([-r, -r, -(r - c), r - c, r, r]) + e
        zs = np.array([z0 + 4, z0 + c, z0, z0, z0 + c, z0 + 4])
        a.plot(xs, zs, col, lw=1)
    a.set_xlim(-5, 5)
    a.set_ylim(0, 12)
    a.set_xlabel("x (mm), section through the bore axis")
    a.set_ylabel("height (mm)")
    a.set_title(
        "pin (r 1.75, 1 mm x 45 deg nose) on the socket:\n"
        "captured at 1.4 mm, stays on top at 2.6 mm"
    )
    a.legend(fontsize=7, loc="lower left")

    a = ax[1]
    ext = np.array(bare.extent()) * 1e3
    a.imshow(pin.labels, origin="lower", extent=ext, cmap="Pastel1", interpolation="nearest")
    tip = load_map("audio_socket").felt()
    a.contour(
        np.linspace(ext[0], ext[1], bare.shape[1]),
        np.linspace(ext[2], ext[3], bare.shape[0]),
        tip.goal_mask().astype(float),
        levels=[0.5],
        colors="k",
        linestyles="--",
    )
    t = np.linspace(0, 2 * np.pi, 200)
    a.plot(1.75 * np.cos(t), 1.75 * np.sin(t), "k:", lw=1)
    for xy, text in [((-12.5, 11.5), "panel"), ((-5, 6), "housing"), ((2.2, 2.2), "goal")]:
        a.annotate(text, xy, fontsize=9)
    a.set_xlim(-13, 13)
    a.set_ylim(-13, 13)
    a.set_title(
        "audio_pin labels (pin-axis positions): panel, housing, goal\n"
        "dashed: probe-tip goal of audio_socket; dotted: 3.5 mm bore"
    )
    a.set_xlabel("x (mm)")
    a.set_ylabel("y (mm)")

    a = ax[2]
    chamfers = np.arange(0.0, 3.01, 0.25) * 1e-3
    for pc, col in [(0.0005, "C1"), (0.001, "C0")]:
        tool = PinTool(AUDIO_PIN.radius, chamfer=pc, friction=AUDIO_PIN.friction)
        means = [expected_random(audio_pin(tool, bore_chamfer=bc)) for bc in chamfers]
        a.plot(chamfers * 1e3, means, "o-", color=col, label=f"pin nose chamfer {pc * 1e3:g} mm")
    a.axhspan(37.37, 60, color="0.8", label="paper: 37.37 (Table 1) .. 60 (Fig. 10)")
    a.axvline(AUDIO_BORE_CHAMFER * 1e3, color="k", ls=":", label="audio_pin's assumption")
    a.set_yscale("log")
    a.set_xlabel("bore entry chamfer (mm, 45 deg)")
    a.set_ylabel("random search, expected touches N / (n_goal + 1)")
    a.set_title("what the paper's random search implies")
    a.legend(fontsize=7)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
