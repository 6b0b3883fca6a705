"""The unknown-yaw benchmark gives the same trials as the whole-plane likelihood did.

``test/fixtures/yaw_reference.json`` holds the per-trial results (touches, success, hole
error) of the probabilistic method with 36 yaw bins on stepped_block (the unknown-yaw
benchmark of docs/benchmarks.md, its first trials), recorded with the likelihood computed
over whole (Y, H, W) planes (the stack belief's gathered paths disabled) and the move's
top masses chosen by value (``methods.infogain.top_masses``: np.argpartition's choice among
ties differed between an AVX2 and an AVX-512 machine). The stack belief gathers the
likelihood at the support (``methods/infogain/shifted_labels``), the same floats by
construction; this pins that the trials are the whole-plane ones.
``test_results_reference.py`` covers the known-yaw methods.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from touch_localizer.bench.runner import OracleKnobs, run_trial
from touch_localizer.core.region_map import load_map
from touch_localizer.methods.infogain.stack_belief import StackBelief

REFERENCE = Path(__file__).resolve().parents[1] / "fixtures" / "yaw_reference.json"


@pytest.fixture(scope="module")
def reference() -> dict:
    return json.loads(REFERENCE.read_text())


def test_yaw_trials_match_the_whole_plane_reference(reference, monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("the whole-plane likelihood ran: the test checks the gathered one")

    monkeypatch.setattr(StackBelief, "dense_likelihood", refuse)
    region_map = load_map(reference["map"])
    knobs = OracleKnobs(true_yaw=math.radians(reference["true_yaw_deg"]))
    got = []
    for k in range(len(reference["per_trial"])):
        r = run_trial(
            reference["method"],
            region_map,
            reference["seed"],
            k,
            params=reference["params"],
            knobs=knobs,
        )
        err = None if r.hole_error is None else round(r.hole_error, 7)
        got.append({"touches": int(r.touches), "success": bool(r.success), "hole_error": err})
    want = [
        {key: t[key] for key in ("touches", "success", "hole_error")}
        for t in reference["per_trial"]
    ]
    assert got == want
