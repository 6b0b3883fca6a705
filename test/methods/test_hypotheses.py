"""The two hypothesis models (cells for the known yaw, the stack for yaw/scale bins) answer
the shared interface alike on the same hypotheses (methods/hypotheses.py)."""

import numpy as np
import pytest

from touch_localizer.core.region_map import load_map
from touch_localizer.methods.candidate_set import CandidateSet
from touch_localizer.methods.grid_belief import Belief
from touch_localizer.methods.hypotheses import HypothesisModel
from touch_localizer.methods.infogain.hypothesis_stack import build_stack
from touch_localizer.methods.infogain.outcomes import outcome_table
from touch_localizer.methods.infogain.stack_belief import StackBelief


def test_cell_set_and_one_bin_stack_agree_on_the_goal_mass():
    m = load_map("audio_socket")
    f = m.felt()
    housing = 1
    cells = CandidateSet.of_label(f, housing)
    stack = build_stack(
        f.labels, m.resolution, m.origin, m.goal_centroid(), m.outside_label, m.goal_label, 3
    )
    sb = StackBelief(stack, outcome_table(m.region_heights, m.goal_label, m.height_tolerance))
    sb.start(housing)
    for model in (cells, sb, Belief(f)):
        assert isinstance(model, HypothesisModel)
    for shift in ([0, 0], [40, -25], [-80, 10], [120, 120]):
        a = cells.goal_mass(np.array(shift))
        b = sb.goal_mass(np.array(shift, float))
        assert a == pytest.approx(b, abs=1e-12)
    assert cells.candidate_area() == pytest.approx(sb.candidate_area(), rel=1e-12)
