"""The uncertain length of a commanded displacement, in Gaussian bins (paper, Sec. 3.3).

The probabilistic registration models the executed length of a displacement d as
N(|d|, sigma) and marginalises over N_d bins. The grid belief uses absolute lengths
(``mu = |d|``); the infogain stack uses relative scales (``mu = 1``, ``sigma = sigma_rel``):
both come from :func:`length_bins`.
"""

from __future__ import annotations

import numpy as np

#: Half-width of the bins in standard deviations: the Gaussian is at 5 % of its peak at the
#: interval ends (paper, Sec. 3.3).
SPAN = 2.45


def length_bins(mu: float, sigma: float, n: int, span: float = SPAN):
    """N_d displacement lengths over [mu - span*sigma, mu + span*sigma] and their weights.

    Lengths below 0 are dropped. ``n == 1`` or ``sigma <= 0``: the deterministic model, one
    bin at mu. Returns ((K,) lengths, (K,) weights summing to 1), K <= n.
    """
    if n == 1 or sigma <= 0:
        return np.array([float(mu)]), np.array([1.0])
    lengths = np.linspace(mu - span * sigma, mu + span * sigma, n)
    lengths = lengths[lengths >= 0]
    w = np.exp(-0.5 * ((lengths - mu) / sigma) ** 2)
    return lengths, w / w.sum()
