"""Results are a contract: for fixed seeds touch-bench gives the same touches, trial for trial.

``test/fixtures/touch_reference.json`` holds the per-trial touch counts of every registered
method on three shipped maps (seed 5, 60 trials, default parameters). A refactor that changes
any of them fails here. Regenerate the file only together with a fix that must change the
results, and say why in the commit::

    python test/bench/test_results_reference.py --write
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from touch_localizer.bench.runner import run_trial
from touch_localizer.core.region_map import load_map
from touch_localizer.methods import METHOD_NAMES

REFERENCE = Path(__file__).resolve().parents[1] / "fixtures" / "touch_reference.json"
MAPS = ("audio_socket", "stepped_block", "taskboard_connector")


def _reference() -> dict:
    return json.loads(REFERENCE.read_text())


def touches_of(map_name: str, method: str, seed: int, trials: int, max_touches: int) -> list:
    region_map = load_map(map_name)
    return [
        run_trial(method, region_map, seed, k, max_touches=max_touches).touches
        for k in range(trials)
    ]


@pytest.mark.parametrize("map_name", MAPS)
@pytest.mark.parametrize("method", METHOD_NAMES)
def test_touches_match_reference_trial_for_trial(map_name, method):
    ref = _reference()
    expected = ref["touches"][map_name][method]
    got = touches_of(map_name, method, ref["seed"], ref["trials"], ref["max_touches"])
    diff = [(k, e, g) for k, (e, g) in enumerate(zip(expected, got, strict=False)) if e != g]
    assert not diff, f"{map_name}/{method}: (trial, reference, now) differ: {diff[:10]}"


def test_reference_covers_every_method():
    ref = _reference()
    for map_name in MAPS:
        assert set(ref["touches"][map_name]) == set(METHOD_NAMES)
        assert all(len(v) == ref["trials"] for v in ref["touches"][map_name].values())


def _write() -> None:
    ref = _reference()
    for map_name in MAPS:
        for method in METHOD_NAMES:
            ref["touches"][map_name][method] = touches_of(
                map_name, method, ref["seed"], ref["trials"], ref["max_touches"]
            )
    REFERENCE.write_text(_compact(ref))


def _compact(ref: dict) -> str:
    """The fixture's layout: one line per map and method, so a diff shows the rows that moved."""
    head = {k: v for k, v in ref.items() if k != "touches"}
    lines = ["{"] + [f"  {json.dumps(k)}: {json.dumps(v)}," for k, v in head.items()]
    lines.append('  "touches": {')
    maps = list(ref["touches"])
    for i, m in enumerate(maps):
        rows = ref["touches"][m]
        lines.append(f"    {json.dumps(m)}: {{")
        lines += [
            f"      {json.dumps(n)}: {json.dumps(v)}" + ("," if j < len(rows) - 1 else "")
            for j, (n, v) in enumerate(rows.items())
        ]
        lines.append("    }" + ("," if i < len(maps) - 1 else ""))
    return "\n".join(lines + ["  }", "}", ""])


if __name__ == "__main__" and "--write" in sys.argv:
    _write()
