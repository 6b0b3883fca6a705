"""`touch-localize`: send one Localize goal, print feedback per touch and the result.

Exit codes: 0 hole found; 1 the localization failed (timeout, max touches, fault, ...);
2 bad arguments; 3 no /localize server, or the goal was rejected (server busy); 4 the server
went away in mid-goal (its action server left the ROS graph: within about 3 s of a SIGKILL,
``LocalizeClient.server_lost``; or no feedback for --silence-factor touch timeouts);
130 / 143 interrupted by SIGINT / SIGTERM (the goal is canceled first).
``--json-out`` is written on every path but bad arguments: the goal's result, or (no result)
``success`` false with ``error`` (no_server, rejected, server_lost, server_silent,
client_timeout, interrupted, internal) and ``message``; always with ``exit_code``.
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import os
import sys
import time

import rclpy

from touch_localizer.core.frames import rotation_from_quaternion
from touch_localizer.core.insertion import insertion_for
from touch_localizer.core.number_args import NumberArgumentParser
from touch_localizer.core.region_map import available_maps, load_map
from touch_localizer.core.share_dirs import maps_dir
from touch_localizer.ros.client import LocalizeClient, make_goal
from touch_localizer.ros.entrypoint import StopRequest, init_rclpy
from touch_localizer.ros.insert_client import InsertClient, insert_summary

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_UNAVAILABLE, EXIT_SERVER_LOST = 0, 1, 2, 3, 4
CANCEL_ACK_S = 3.0  # s to wait for the server to acknowledge a cancel (--cancel-timeout)
RESULT_AFTER_CANCEL_S = 5.0  # s to wait for the canceled goal's result
# s to wait, after the result, for the feedback of its last touch (LocalizeClient.wait_for_touch)
FEEDBACK_AFTER_RESULT_S = 5.0
POLL_S = 0.2

ERROR_NAMES = {
    0: "none",
    1: "invalid_goal",
    2: "timeout",
    3: "canceled",
    4: "max_touches",
    5: "robot_fault",
    6: "inconsistent",
    7: "internal",
    8: "shutdown",
}


def parse_args(argv=None):
    p = _parser()
    args = p.parse_args(argv)
    _check(p, args)
    return args


def _parser() -> argparse.ArgumentParser:
    p = NumberArgumentParser(
        prog="touch-localize",
        description="Find a hole by touch: send a Localize goal to localizer_node, print the "
        "search state after every touch and the result.",
    )
    p.add_argument("--map", required=True, help="installed map name, e.g. audio_socket")
    p.add_argument("--method", default="alg1", help="alg1, alg2, probabilistic, ... (default alg1)")
    p.add_argument(
        "--guess",
        type=float,
        nargs=3,
        required=True,
        metavar=("X", "Y", "Z"),
        help="m, robot frame: a point believed to be above the hole (first touch)",
    )
    p.add_argument(
        "--base-height",
        type=float,
        default=None,
        help="m: the map datum along the map normal, robot frame; omit when unknown",
    )
    p.add_argument(
        "--orientation",
        type=float,
        nargs=4,
        default=(0.0, 0.0, 0.0, 1.0),
        metavar=("QX", "QY", "QZ", "QW"),
        help="map orientation in the robot frame (default identity: facing up)",
    )
    p.add_argument("--max-touches", type=int, default=60)
    p.add_argument("--touch-timeout", type=float, default=30.0, help="s per touch")
    p.add_argument(
        "--params", default="", help='method parameters, YAML/JSON mapping, e.g. "{n_d: 20}"'
    )
    p.add_argument(
        "--yaw",
        type=float,
        nargs=3,
        default=None,
        metavar=("MIN", "MAX", "BINS"),
        help="unknown yaw range (rad) and number of hypotheses",
    )
    p.add_argument("--frame", default="fr3_link0", help="robot base frame of --guess")
    p.add_argument(
        "--server-timeout", type=float, default=20.0, help="s to wait for the /localize server"
    )
    p.add_argument("--timeout", type=float, default=600.0, help="s to wait for the result")
    p.add_argument(
        "--silence-factor",
        type=float,
        default=3.0,
        help="give up when no feedback arrived for this many touch timeouts (the localizer "
        "aborts a goal itself after one touch timeout without an answer; default 3)",
    )
    p.add_argument(
        "--cancel-timeout",
        type=float,
        default=CANCEL_ACK_S,
        help=f"s to wait for the server to acknowledge a cancel (default {CANCEL_ACK_S:g})",
    )
    p.add_argument("--json-out", default=None, help="write the result as JSON to this file")
    p.add_argument(
        "--insert",
        action="store_true",
        help="after a success, insert the tool at the reported hole (the robot's /insert "
        "action; needs --base-height); the result gains inserted, insert_depth_mm, ...",
    )
    p.add_argument("--quiet", action="store_true", help="no per-touch lines")
    return p


def _check(p: argparse.ArgumentParser, args) -> None:
    """Values argparse's types do not check: ``p.error`` (exit 2, one line) on the first bad one."""
    nums = list(args.guess) + list(args.orientation) + [args.touch_timeout, args.timeout]
    if args.base_height is not None:
        nums.append(args.base_height)
    if not all(math.isfinite(v) for v in nums):
        p.error("numbers must be finite")
    if args.max_touches < 1:
        p.error("--max-touches must be >= 1")
    if args.touch_timeout <= 0:
        p.error("--touch-timeout must be > 0")
    if not (math.isfinite(args.silence_factor) and args.silence_factor >= 1.0):
        p.error("--silence-factor must be a number >= 1")
    if not (math.isfinite(args.cancel_timeout) and args.cancel_timeout > 0):
        p.error("--cancel-timeout must be a number > 0")
    if args.insert and args.base_height is None:
        p.error("--insert needs --base-height (the hole opening's height comes from it)")
    if args.yaw is not None and (args.yaw[2] < 0 or args.yaw[2] != int(args.yaw[2])):
        p.error("--yaw BINS must be a non-negative integer")


def print_state(st) -> None:
    e = st.estimate
    print(
        f"touch {st.touches:3d}: {st.last_region:<14s} candidates "
        f"{st.candidate_area * 1e6:9.3f} mm^2  estimate [{e.x:.4f}, {e.y:.4f}, {e.z:.4f}] m",
        flush=True,
    )


def result_dict(result, status) -> dict:
    p = result.hole_position.point
    return {
        "success": bool(result.success),
        "touches": int(result.touches),
        "elapsed_s": float(result.elapsed),
        "error_code": int(result.error_code),
        "error": ERROR_NAMES.get(int(result.error_code), str(result.error_code)),
        "message": result.message,
        "hole_position": [p.x, p.y, p.z],
        "frame_id": result.hole_position.header.frame_id,
        "yaw": float(result.yaw),
        "yaw_observable": bool(result.yaw_observable),
        "status": int(status or 0),
    }


def goal_of(args):
    yaw_range, yaw_bins = (0.0, 0.0), 0
    if args.yaw is not None:
        yaw_range, yaw_bins = (args.yaw[0], args.yaw[1]), int(args.yaw[2])
    return make_goal(
        args.map,
        args.method,
        args.guess,
        base_height=args.base_height,
        orientation=args.orientation,
        max_touches=args.max_touches,
        touch_timeout=args.touch_timeout,
        method_params=args.params,
        yaw_range=yaw_range,
        yaw_bins=yaw_bins,
        frame_id=args.frame,
    )


NOT_INSERTED = {"inserted": False, "insert_depth_mm": 0.0, "insert_reason": "not localized"}


def insert_at_hole(args, hole) -> dict:
    """Insert the tool at the reported hole (core.insertion.insertion_for); the JSON fields."""
    req = insertion_for(
        load_map(args.map),
        hole,
        rotation_from_quaternion(args.orientation),
        args.base_height,
    )
    client = InsertClient()
    try:
        result = client.insert(req, frame_id=args.frame)
    finally:
        client.destroy()
    if result is None:
        say("no /insert server answered (is the sim running?)")
        return dict(NOT_INSERTED, insert_reason="no /insert server answered")
    fields = insert_summary(result)
    verdict = "INSERTED" if result.inserted else "NOT INSERTED"
    print(f"{verdict}: {result.reason}", flush=True)
    return fields


def say(text: str) -> None:
    print(f"touch-localize: {text}", file=sys.stderr, flush=True)


class Ended(Exception):
    """The run ended without the goal's own result: its exit code, a name for the JSON's
    ``error`` and the reason."""

    def __init__(self, code: int, error: str, message: str):
        super().__init__(message)
        self.code, self.error, self.message = code, error, message


def cancel_and_wait(client: LocalizeClient, why: str, ack_timeout: float) -> None:
    """Cancel the goal, wait briefly for the acknowledgement and for the final result."""
    if client.cancel(timeout=ack_timeout):
        say(f"{why}: goal canceled")
        client.wait(timeout=RESULT_AFTER_CANCEL_S)
    else:
        say(f"{why}: the server did not acknowledge the cancel within {ack_timeout:g} s")


def check_progress(client: LocalizeClient, args, stop: StopRequest, deadline: float) -> None:
    """Raise Ended when the run must end without waiting for the result any longer."""
    if stop.is_set():
        why = f"interrupted ({stop.signal_name})"
        cancel_and_wait(client, why, args.cancel_timeout)
        raise Ended(stop.exit_code, "interrupted", f"{why}: goal canceled")
    if time.monotonic() > deadline:
        why = f"no result within {args.timeout:g} s"
        cancel_and_wait(client, why, args.cancel_timeout)
        raise Ended(EXIT_FAILED, "client_timeout", why)
    silence = args.silence_factor * args.touch_timeout
    if client.seconds_since_news() > silence:
        why = (
            f"no feedback for {silence:g} s ({args.silence_factor:g} x --touch-timeout): the "
            "localizer is hung or gone"
        )
        say(f"{why}; canceling")
        client.cancel(timeout=1.0)  # in case it is only hung: it must not go on touching
        client.abandon()
        raise Ended(EXIT_SERVER_LOST, "server_silent", why)


def follow(client: LocalizeClient, args, stop: StopRequest) -> None:
    """Print feedback until the result; Ended when the run ends otherwise."""
    deadline = time.monotonic() + args.timeout
    while not client.is_done():
        check_progress(client, args, stop, deadline)
        st = client.get_feedback(timeout=POLL_S)
        if st is not None and not args.quiet:
            print_state(st)
    if client.server_lost:
        why = "the /localize server disappeared in mid-goal (did localizer_node die?)"
        say(why)
        client.abandon()
        raise Ended(EXIT_SERVER_LOST, "server_lost", why)
    # The result may overtake the last touch's feedback: one line per touch. (A goal canceled
    # between a touch's update and its feedback has none for that touch: no wait then.)
    result = client.get_result()
    if result is not None and result.error_code != result.ERROR_CANCELED:
        client.wait_for_touch(int(result.touches), FEEDBACK_AFTER_RESULT_S)
    while (st := client.get_feedback(timeout=0.0)) is not None:
        if not args.quiet:
            print_state(st)


def report(client: LocalizeClient, args) -> tuple[int, dict]:
    result = client.get_result()
    out = result_dict(result, client.status)
    if out["success"]:
        h = out["hole_position"]
        print(
            f"FOUND: {result.message}; {out['touches']} touches in {out['elapsed_s']:.2f} s; "
            f"hole at [{h[0]:.4f}, {h[1]:.4f}, {h[2]:.4f}] m ({out['frame_id']})",
            flush=True,
        )
    else:  # a failed goal has no hole: its position field is not printed
        print(
            f"FAILED ({out['error']}): {result.message}; {out['touches']} touches in "
            f"{out['elapsed_s']:.2f} s",
            flush=True,
        )
    if args.insert:
        out.update(insert_at_hole(args, out["hole_position"]) if out["success"] else NOT_INSERTED)
    return (EXIT_OK if out["success"] else EXIT_FAILED), out


def map_note(name: str) -> str:
    """Whether ``name`` is a map of core.share_dirs.maps_dir (shipped, or $TOUCH_MAPS_DIR's), said
    beside "no /localize server" (a misspelt map is not the missing server); a server judges it."""
    maps = available_maps()
    where = f"a map in {maps_dir()}" if os.environ.get("TOUCH_MAPS_DIR") else "a shipped map"
    if name in maps:
        return f"map {name!r} is {where}: the server is what is missing"
    close = difflib.get_close_matches(name, maps, n=1)
    return (
        f"map {name!r} is not {where} ({', '.join(maps) or 'none'}); with a server, an "
        "unknown map is the server's INVALID_GOAL"
        + (f". Did you mean {close[0]!r}?" if close else "")
    )


def ended_dict(client: LocalizeClient, args, ended: Ended, t0: float) -> dict:
    """The JSON of a run that ended without its own result: what the client saw (the
    canceled goal's result, when it came), ``error`` and ``message`` saying why."""
    result = client.get_result()
    if result is not None:
        out = result_dict(result, client.status)
    else:
        seen = [int(st.touches) for st in client.feedback]
        out = {
            "success": False,
            "touches": max(seen, default=0),
            "elapsed_s": time.monotonic() - t0,
            "error_code": None,
            "hole_position": None,
            "frame_id": args.frame,
            "yaw": None,
            "yaw_observable": False,
            "status": 0,
        }
    out.update(success=False, error=ended.error, message=ended.message)
    if args.insert:
        out.update(NOT_INSERTED)
    return out


def run(client: LocalizeClient, args, stop: StopRequest) -> tuple[int, dict]:
    """Send the goal and follow it: (exit code, the JSON of --json-out)."""
    t0 = time.monotonic()
    try:
        if not client.wait_for_server(timeout=args.server_timeout):
            why = (
                f"no /localize server within {args.server_timeout:g} s "
                "(is localizer_node running, same ROS_DOMAIN_ID?)"
            )
            say(why)
            say(map_note(args.map))
            raise Ended(EXIT_UNAVAILABLE, "no_server", why)
        if stop.is_set():
            raise Ended(stop.exit_code, "interrupted", f"interrupted ({stop.signal_name})")
        if not client.send_goal(goal_of(args)):
            why = f"goal not accepted: {client.refusal}"
            say(why)
            raise Ended(EXIT_UNAVAILABLE, "rejected", why)
        follow(client, args, stop)
        return report(client, args)
    except Ended as ended:
        return ended.code, ended_dict(client, args, ended, t0)


def write_json(path: str | None, out: dict, code: int) -> None:
    if path:
        with open(path, "w") as f:
            json.dump(dict(out, exit_code=code), f, indent=2)


def main(argv=None) -> int:
    args = parse_args(argv)
    # SIGINT/SIGTERM set a flag that the feedback loop checks: it cancels the goal first
    stop = init_rclpy([], "touch-localize")
    try:
        with LocalizeClient() as client:
            code, out = run(client, args, stop)
        write_json(args.json_out, out, code)
        return code
    except Exception as exc:  # a bug: the JSON still says the run failed, then the traceback
        out = {"success": False, "touches": 0, "error": "internal", "message": repr(exc)}
        write_json(args.json_out, out, EXIT_FAILED)
        raise
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
