"""``touch-replay play``: republish a recording onto its topics (the one ROS part of replay)."""

import threading
import time

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from touch_localizer.replay.summary import touch_rows
from touch_localizer.ros.msgdefs import get_message


def play_recording(args, rec) -> int:
    """Republish ``rec`` (a checked, non-empty recording) as ``args`` say; ValueError on a
    message type that cannot be loaded."""

    topics = sorted(rec.counts())
    if args.topic:
        topics = [t for t in topics if t in set(args.topic)]
    topics = [t for t in topics if t not in set(args.exclude)]
    if args.answer_targets:
        topics = [t for t in topics if t not in ("/touch/contact", "/touch/probe_target")]
    rclpy.init()
    node = rclpy.create_node("touch_replay")
    pubs = {}
    try:
        for ch in rec.channels.values():
            if ch.topic not in topics and not (
                args.answer_targets and ch.topic == "/touch/contact"
            ):
                continue
            latched = "transient_local" in ch.metadata.get("offered_qos_profiles", "")
            qos = QoSProfile(
                depth=100,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL
                if latched
                else DurabilityPolicy.VOLATILE,
            )
            msgtype = rec.schemas[ch.schema_id].name
            pubs[ch.topic] = node.create_publisher(get_message(msgtype), ch.topic, qos)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        spin = threading.Thread(target=executor.spin, daemon=True)
        spin.start()
        if args.answer_targets:
            _answer_targets(
                node,
                rec,
                pubs["/touch/contact"],
                get_message,
                serialize_message,
                deserialize_message,
            )
        msgs = [m for m in rec.messages if m.topic in topics]
        print(
            f"playing {len(msgs)} messages on {len(topics)} topics at {args.rate:g}x"
            f"{' (answering targets with the recorded contacts)' if args.answer_targets else ''}",
            flush=True,
        )
        if args.wait_subscribers > 0:
            deadline = time.monotonic() + args.wait_subscribers
            while time.monotonic() < deadline and not all(
                p.get_subscription_count() > 0 for p in pubs.values()
            ):
                time.sleep(0.05)
        t_rec0, t_wall0 = msgs[0].log_time if msgs else 0, time.monotonic()
        for m in msgs:
            due = t_wall0 + (m.log_time - t_rec0) * 1e-9 / args.rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            pubs[m.topic].publish(m.data)
        if args.answer_targets:
            print("all recorded messages played; answering targets until Ctrl-C", flush=True)
            while rclpy.ok():
                time.sleep(0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _answer_targets(node, rec, contact_pub, get_message, serialize_message, deserialize_message):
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


# ---------------------------------------------------------------- main
