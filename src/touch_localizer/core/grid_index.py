"""Flat indices into C-ordered grids: the ONE place that decodes them.

Hypotheses are stored as flat indices: ``row * W + col`` into an (H, W) map, or
``(bin * H + row) * W + col`` into a (Y, H, W) hypothesis stack (yaw class x displacement
scale bins). These helpers turn them back into bins and cells.
"""

from __future__ import annotations

import numpy as np


def unflatten(flat, shape: tuple) -> tuple:
    """Flat indices into a grid of ``shape`` ((H, W) or (Y, H, W)) -> one index array per
    axis: (rows, cols) or (bins, rows, cols). Like ``np.unravel_index`` without its range
    check (the indices come from the grid itself)."""
    flat = np.asarray(flat)
    *lead, w = shape
    rest, col = np.divmod(flat, w)
    if not lead:
        return (col,)
    if len(lead) == 1:
        return rest, col
    b, row = np.divmod(rest, lead[-1])
    return b, row, col


def cells_of_flat(flat, shape: tuple) -> np.ndarray:
    """(N,) flat indices into a grid of ``shape`` -> (N, 2) int [row, col] (bins dropped)."""
    idx = unflatten(flat, shape)
    return np.stack(idx[-2:], axis=-1)


def bins_of_flat(flat, shape: tuple) -> np.ndarray:
    """(N,) flat indices into a (Y, H, W) stack -> (N,) bin index."""
    return np.asarray(flat) // (shape[-2] * shape[-1])


def plane_index_of_flat(flat, shape: tuple) -> np.ndarray:
    """(N,) flat indices into a (Y, H, W) stack -> (N,) ``row * W + col`` (bin dropped)."""
    return np.asarray(flat) % (shape[-2] * shape[-1])


def flat_in_larger(flat, shape: tuple, larger: tuple) -> np.ndarray:
    """(N,) flat indices into a (Y, H, W) grid -> (N,) int64 flat indices of the same
    (bin, row, col) in a (Y', H', W') grid with H' >= H, W' >= W: ``(bin * H' + row) * W'
    + col``, without decoding all three (two divisions instead of two divmods)."""
    flat = np.asarray(flat, np.int64)
    _, H, W = shape
    _, H2, W2 = larger
    out = flat // W
    out *= W2 - W
    out += flat
    rest = flat // (H * W)
    rest *= (H2 - H) * W2
    out += rest
    return out
