"""``touch-replay play``: republish a recording onto its topics (the one ROS part of replay)."""

import threading
import time

import numpy as np
import rclpy
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from touch_localizer.replay.summary import touch_rows
from touch_localizer.ros.entrypoint import run_node
from touch_localizer.ros.msgdefs import get_message


def play_recording(args, rec) -> int:
    """Republish ``rec`` (a checked, non-empty recording) as ``args`` say; ValueError on a
    message type that cannot be loaded. Ends when every message is out (with
    ``--answer-targets``: on SIGINT/SIGTERM), exit code 0 either way."""
    topics = sorted(rec.counts())
    if args.topic:
        topics = [t for t in topics if t in set(args.topic)]
    topics = [t for t in topics if t not in set(args.exclude)]
    if args.answer_targets:
        topics = [t for t in topics if t not in ("/touch/contact", "/touch/probe_target")]
    player: list[threading.Thread] = []

    def make_node(stop):
        node = rclpy.create_node("touch_replay")
        pubs = _publishers(node, rec, topics, args.answer_targets)
        if args.answer_targets:
            _answer_targets(node, rec, pubs["/touch/contact"])
        msgs = [m for m in rec.messages if m.topic in topics]
        # publishing runs beside the executor, which the main thread spins (run_node)
        player.append(
            threading.Thread(
                target=_play, args=(args, msgs, pubs, stop), name="touch-replay-play", daemon=True
            )
        )
        player[0].start()
        return node

    def join_player(_node, _spin):
        if player:
            player[0].join(timeout=5.0)

    return run_node(make_node, prog="touch-replay play", argv=[], on_stop=join_player)


def _publishers(node, rec, topics, answer_targets) -> dict:
    """One publisher per played topic (and /touch/contact when answering targets), latched
    where the recorded publisher was."""
    pubs = {}
    for ch in rec.channels.values():
        if ch.topic not in topics and not (answer_targets and ch.topic == "/touch/contact"):
            continue
        latched = "transient_local" in ch.metadata.get("offered_qos_profiles", "")
        qos = QoSProfile(
            depth=100,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )
        msgtype = rec.schemas[ch.schema_id].name
        pubs[ch.topic] = node.create_publisher(get_message(msgtype), ch.topic, qos)
    return pubs


def _play(args, msgs, pubs, stop) -> None:
    """Publish ``msgs`` at the recorded pace (times ``args.rate``) until done or ``stop``."""
    played = {m.topic for m in msgs}
    print(
        f"playing {len(msgs)} messages on {len(played)} topics at {args.rate:g}x"
        f"{' (answering targets with the recorded contacts)' if args.answer_targets else ''}",
        flush=True,
    )
    if args.wait_subscribers > 0:
        deadline = time.monotonic() + args.wait_subscribers
        while time.monotonic() < deadline and not all(
            p.get_subscription_count() > 0 for p in pubs.values()
        ):
            if stop.wait(0.05):
                return
    t_rec0, t_wall0 = msgs[0].log_time if msgs else 0, time.monotonic()
    for m in msgs:
        due = t_wall0 + (m.log_time - t_rec0) * 1e-9 / args.rate
        if stop.wait(max(0.0, due - time.monotonic())):
            return
        pubs[m.topic].publish(m.data)
    if args.answer_targets:
        print("all recorded messages played; answering targets until Ctrl-C", flush=True)
    else:
        for pub in pubs.values():  # reliable delivery of the last messages before exiting
            pub.wait_for_all_acked(Duration(seconds=2.0))
        print(f"played {len(msgs)} messages", flush=True)
        stop.set()


def _answer_targets(node, rec, contact_pub):
    """Answer the k-th live ProbeTarget with the recording's k-th answered Contact (id rewritten).

    A localizer given the same goal then re-runs the recorded search without the robot; a
    target that differs from the recorded one (other method or guess) is reported."""

    rows = touch_rows(rec)
    contacts = {rec.decode(m).target_id: m for m in rec.on("/touch/contact")}
    Contact = get_message("touch_msgs/msg/Contact")
    Target = get_message("touch_msgs/msg/ProbeTarget")
    queue = [(r, contacts[r.target_id]) for r in rows if r.target_id in contacts]
    state = {"k": 0}

    def on_target(t):
        k = state["k"]
        if k >= len(queue):
            node.get_logger().warn(f"target {t.target_id}: the recording has no more contacts")
            return
        row, m = queue[k]
        state["k"] = k + 1
        c = deserialize_message(m.data, Contact)
        start = np.array([t.start.x, t.start.y, t.start.z])
        if np.linalg.norm(start - np.array(row.start)) > 1e-6:
            node.get_logger().warn(
                f"target {t.target_id} starts at {start.round(5).tolist()}, "
                f"the recorded touch {k + 1} at {np.round(row.start, 5).tolist()}"
            )
        c.target_id = t.target_id
        contact_pub.publish(serialize_message(c))

    node.create_subscription(
        Target,
        "/touch/probe_target",
        on_target,
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE),
    )
