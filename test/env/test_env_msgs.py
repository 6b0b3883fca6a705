"""touch_msgs: the generated Python types import, carry the contract's fields and constants,
and survive CDR serialization (what goes over the wire and into MCAP files) unchanged."""

import math
import os

import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PointStamped, Quaternion, Vector3
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Header

from touch_msgs.action import Localize
from touch_msgs.msg import Contact, ProbeTarget, SearchState

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

f64 = st.floats(allow_nan=False, allow_infinity=True, width=64)
u32 = st.integers(min_value=0, max_value=2**32 - 1)
u8 = st.integers(min_value=0, max_value=255)
# Any unicode except NUL: ROS strings are UTF-8 C strings (a NUL ends them on the wire).
text = st.text(
    alphabet=st.characters(exclude_characters="\x00", exclude_categories=("Cs",)), max_size=40
)


@st.composite
def headers(draw):
    return Header(
        stamp=Time(
            sec=draw(st.integers(-(2**31), 2**31 - 1)), nanosec=draw(st.integers(0, 999_999_999))
        ),
        frame_id=draw(text),
    )


@st.composite
def points(draw):
    return Point(x=draw(f64), y=draw(f64), z=draw(f64))


@st.composite
def probe_targets(draw):
    return ProbeTarget(
        header=draw(headers()),
        target_id=draw(u32),
        mode=draw(st.sampled_from([ProbeTarget.MODE_TOUCH, ProbeTarget.MODE_SWEEP])),
        start=draw(points()),
        approach=Vector3(x=draw(f64), y=draw(f64), z=draw(f64)),
        max_travel=draw(f64),
        approach_speed=draw(f64),
        force_threshold=draw(f64),
        waypoints=draw(st.lists(points(), max_size=20)),
        press_force=draw(f64),
        sample_spacing=draw(f64),
        drop_depth=draw(f64),
    )


@st.composite
def contacts(draw):
    return Contact(
        header=draw(headers()),
        target_id=draw(u32),
        status=draw(st.sampled_from([Contact.CONTACT, Contact.NO_CONTACT, Contact.FAULT])),
        reason=draw(text),
        point=draw(points()),
        force=draw(f64),
        travel=draw(f64),
        samples=draw(st.lists(points(), max_size=50)),
        dropped=draw(st.booleans()),
    )


@st.composite
def search_states(draw):
    return SearchState(
        header=draw(headers()),
        goal_id=draw(text),
        method=draw(text),
        touches=draw(u32),
        estimate=draw(points()),
        candidate_area=draw(f64),
        last_region=draw(text),
        base_height_resolved=draw(st.booleans()),
        yaw=draw(f64),
        yaw_observable=draw(st.booleans()),
    )


@st.composite
def localize_goals(draw):
    return Localize.Goal(
        map_name=draw(text),
        method=draw(text),
        initial_guess=PointStamped(header=draw(headers()), point=draw(points())),
        map_orientation=Quaternion(x=draw(f64), y=draw(f64), z=draw(f64), w=draw(f64)),
        base_height_known=draw(st.booleans()),
        base_height=draw(f64),
        max_touches=draw(u32),
        touch_timeout=draw(f64),
        method_params=draw(text),
        yaw_min=draw(f64),
        yaw_max=draw(f64),
        yaw_bins=draw(u32),
    )


@st.composite
def localize_results(draw):
    return Localize.Result(
        success=draw(st.booleans()),
        hole_position=PointStamped(header=draw(headers()), point=draw(points())),
        touches=draw(u32),
        elapsed=draw(f64),
        error_code=draw(u8),
        message=draw(text),
        yaw=draw(f64),
        yaw_observable=draw(st.booleans()),
    )


@st.composite
def localize_feedbacks(draw):
    return Localize.Feedback(state=draw(search_states()))


def roundtrip(msg):
    data = serialize_message(msg)
    assert isinstance(data, bytes) and len(data) > 0
    back = deserialize_message(data, type(msg))
    assert back is not msg
    return back


# Generated message classes compare field by field (__eq__), nested messages and arrays included.
@pytest.mark.parametrize(
    "strategy",
    [
        probe_targets(),
        contacts(),
        search_states(),
        localize_goals(),
        localize_results(),
        localize_feedbacks(),
    ],
    ids=[
        "ProbeTarget",
        "Contact",
        "SearchState",
        "Localize.Goal",
        "Localize.Result",
        "Localize.Feedback",
    ],
)
@pytest.mark.property
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_roundtrip_through_cdr(strategy, data):
    msg = data.draw(strategy)
    assert roundtrip(msg) == msg


def test_roundtrip_keeps_nan_fields():
    # NaN != NaN, so the equality test above excludes it; the wire must still carry it.
    back = roundtrip(Contact(force=math.nan, point=Point(x=math.nan)))
    assert math.isnan(back.force) and math.isnan(back.point.x)


def test_sweep_arrays_keep_order_and_length():
    samples = [Point(x=float(i), y=-float(i), z=0.001 * i) for i in range(1000)]
    back = roundtrip(Contact(samples=samples, dropped=True))
    assert [p.x for p in back.samples] == [float(i) for i in range(1000)]
    assert back.dropped is True


def test_constants_are_distinct_and_as_documented():
    assert (Contact.CONTACT, Contact.NO_CONTACT, Contact.FAULT) == (0, 1, 2)
    assert (ProbeTarget.MODE_TOUCH, ProbeTarget.MODE_SWEEP) == (0, 1)
    codes = [getattr(Localize.Result, n) for n in dir(Localize.Result) if n.startswith("ERROR_")]
    assert len(codes) == 9 and sorted(codes) == list(range(9))
    assert Localize.Result.ERROR_NONE == 0


def test_default_goal_has_identity_orientation():
    # An unset map_orientation must mean "socket facing up", not a zero quaternion.
    q = Localize.Goal().map_orientation
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)


def test_field_types_are_enforced_when_checked():
    # Jazzy checks field types only with check_fields=True (or ROS_PYTHON_CHECK_FIELDS=1).
    with pytest.raises(AssertionError):
        Contact(check_fields=True, target_id=-1)  # uint32
    with pytest.raises(AssertionError):
        Contact(check_fields=True, status=256)  # uint8
    with pytest.raises(AssertionError):
        ProbeTarget(check_fields=True, max_travel="far")


def test_action_types_are_registered_for_rclpy():
    # The action's hidden service/message types must exist for an ActionServer/Client.
    for name in (
        "SendGoalService",
        "GetResultService",
        "CancelGoalService",
        "FeedbackMessage",
        "GoalStatusMessage",
    ):
        assert hasattr(Localize.Impl, name), name
    fb = Localize.Impl.FeedbackMessage()
    fb.feedback.state.touches = 3
    assert roundtrip(fb).feedback.state.touches == 3


def test_installed_definitions_match_the_sources():
    # A stale environment (sources changed, setup.sh not rerun) must not pass silently.
    from ament_index_python.packages import get_package_share_directory

    share = get_package_share_directory("touch_msgs")
    for sub, ext in (("msg", ".msg"), ("action", ".action")):
        src_dir = os.path.join(REPO, "src", "touch_msgs", sub)
        names = sorted(n for n in os.listdir(src_dir) if n.endswith(ext))
        assert names, src_dir
        for name in names:
            with (
                open(os.path.join(src_dir, name), "rb") as a,
                open(os.path.join(share, sub, name), "rb") as b,
            ):
                assert a.read() == b.read(), (
                    f"{sub}/{name} differs from the installed one: run scripts/setup.sh"
                )
