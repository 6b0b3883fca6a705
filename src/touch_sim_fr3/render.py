"""Headless pictures of the arm, probe and object: PNG snapshots and a short animated GIF.

Off-screen rendering needs an OpenGL backend: ``MUJOCO_GL=egl`` (default here when unset) or
``osmesa``. Without a usable GL the renderer says so once and the run carries on without
pictures.
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image


class SnapshotRenderer:
    """Renders the scene's cameras into PNG files (and collects frames for a GIF)."""

    def __init__(
        self, model, out_dir, width: int = 480, height: int = 360, max_frames: int = 300, log=print
    ):
        self.out_dir = Path(out_dir)
        self.log = log
        self.frames: list[np.ndarray] = []
        self.last: dict[str, np.ndarray] = {}
        self.max_frames = max_frames
        self.ok = False
        self.reason = ""
        os.environ.setdefault("MUJOCO_GL", "egl")
        try:
            self._mujoco = mujoco
            self.renderer = mujoco.Renderer(model, height, width)
            self.out_dir.mkdir(parents=True, exist_ok=True)
            self.ok = True
        except Exception as exc:  # noqa: BLE001 - any GL failure means "no pictures"
            self.reason = (
                f"rendering disabled: no usable OpenGL (MUJOCO_GL="
                f"{os.environ.get('MUJOCO_GL')}): {exc}"
            )
            self.log(self.reason)

    def _render(self, data, camera: str) -> np.ndarray | None:
        if not self.ok:
            return None
        try:
            self.renderer.update_scene(data, camera=camera)
            return self.renderer.render().copy()
        except Exception as exc:  # noqa: BLE001
            self.ok = False
            self.reason = f"rendering stopped: {exc}"
            self.log(self.reason)
            return None

    def snapshot(self, data, name: str, cameras=("overview", "closeup")) -> list[Path]:
        """Write one PNG per camera; returns the paths written (none without GL)."""
        paths = []
        for cam in cameras:
            img = self._render(data, cam)
            if img is None:
                break
            self.last[cam] = img
            p = self.out_dir / f"{name}_{cam}.png"
            Image.fromarray(img).save(p)
            paths.append(p)
        return paths

    def add_frame(self, data=None, camera: str = "closeup") -> None:
        """Append a GIF frame: a fresh render, or (data None) the last snapshot's picture."""
        if len(self.frames) >= self.max_frames:
            return
        img = self.last.get(camera) if data is None else self._render(data, camera)
        if img is not None:
            self.frames.append(img[::2, ::2])

    def write_gif(self, name: str = "run", fps: int = 10) -> Path | None:
        if not self.frames:
            return None
        p = self.out_dir / f"{name}.gif"
        imgs = [Image.fromarray(f) for f in self.frames]
        imgs[0].save(p, save_all=True, append_images=imgs[1:], duration=int(1000 / fps), loop=0)
        return p

    def close(self) -> None:
        if self.ok:
            try:
                self.renderer.close()
            except Exception:  # noqa: BLE001
                pass
        self.ok = False
