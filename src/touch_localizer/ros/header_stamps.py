"""The header stamp of a serialized (CDR) message, read without decoding it.

The recorder logs each message at its header stamp, so that MCAP log times and header stamps
share one clock (Foxglove looks transforms up at header stamps and plots by log time). The
stamp sits at a fixed place for the types that carry one:

- first field a std_msgs/Header or a builtin_interfaces/Time (JointState, Contact, Clock, ...):
  int32 sec, uint32 nanosec right after the 4-byte encapsulation header;
- first field a sequence whose elements start with a Header (tf2_msgs/TFMessage,
  visualization_msgs/MarkerArray): the first element's stamp after the uint32 length, when
  the sequence is not empty.

Anything else (std_msgs/String, an empty TFMessage) has no stamp: the caller uses its clock.
"""

from __future__ import annotations

import re
import struct
from collections.abc import Callable
from functools import cache

from touch_localizer.ros.msgdefs import get_message, normalize_type

_STAMPED = ("std_msgs/Header", "builtin_interfaces/Time")
_SEQUENCE = re.compile(r"^sequence<([A-Za-z0-9_]+/[A-Za-z0-9_]+)(?:, \d+)?>$")


def _first_field_type(type_name: str) -> str:
    fields = get_message(type_name).get_fields_and_field_types()
    return next(iter(fields.values()), "")


def _stamp_at(data: bytes, offset: int) -> int:
    little = len(data) > 1 and data[1] & 1  # CDR encapsulation: 0x0001 = little endian
    sec, nanosec = struct.unpack_from("<iI" if little else ">iI", data, offset)
    return sec * 1_000_000_000 + nanosec


@cache
def stamp_reader(type_name: str) -> Callable[[bytes], int | None]:
    """A function: serialized message of ``type_name`` -> its header stamp in ns, or None."""
    first = _first_field_type(normalize_type(type_name))
    if first in _STAMPED:
        return lambda data: _stamp_at(data, 4) if len(data) >= 12 else None
    m = _SEQUENCE.match(first)
    if m and _first_field_type(normalize_type(m.group(1))) in _STAMPED:

        def first_element(data: bytes) -> int | None:
            if len(data) < 16:
                return None
            little = data[1] & 1
            (count,) = struct.unpack_from("<I" if little else ">I", data, 4)
            return _stamp_at(data, 8) if count > 0 else None

        return first_element
    return lambda data: None
