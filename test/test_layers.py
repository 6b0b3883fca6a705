"""The layers of docs/ARCHITECTURE.md, checked on the source so that they cannot regress.

- Every module that imports ROS (rclpy, rosidl, touch_msgs, any ``*_msgs`` or
  ``*_interfaces`` package) lives in a subpackage named ``ros``; outside ``ros/`` nothing
  imports ROS, not even inside a function.
- The ROS-free layers (core, methods, mapping, bench, replay, and the sim's core) never import
  from ``cli/`` or ``ros/``.
- No source file is longer than 450 lines.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGES = ("touch_localizer", "touch_sim_fr3")
ROS_FREE_LAYERS = ("core", "methods", "mapping", "bench", "replay")
MAX_LINES = 450


def modules() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (SRC / pkg).rglob("*.py"))


def imported_modules(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``path``, at any depth."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = ".".join(path.relative_to(SRC).with_suffix("").parts[:-1])
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module
            found.append((node.lineno, name))
            found += [(node.lineno, f"{name}.{a.name}") for a in node.names]
    return found


def is_ros(module: str) -> bool:
    top = module.split(".")[0]
    return (
        top in ("rclpy", "touch_msgs", "rosidl_runtime_py", "rosbag2_py", "launch", "launch_ros")
        or top.startswith("rosidl")
        or top.endswith(("_msgs", "_interfaces"))
    )


def in_ros_package(path: Path) -> bool:
    return "ros" in path.relative_to(SRC).parts[:-1]


def layer_of(path: Path) -> str | None:
    parts = path.relative_to(SRC).parts
    return parts[1] if parts[0] == "touch_localizer" and len(parts) > 2 else None


def test_the_source_tree_is_found():
    names = {p.relative_to(SRC).as_posix() for p in modules()}
    assert "touch_localizer/core/region_map.py" in names
    assert "touch_localizer/ros/localizer_node.py" in names
    assert len(names) > 40


@pytest.mark.parametrize("path", modules(), ids=lambda p: p.relative_to(SRC).as_posix())
def test_only_ros_subpackages_import_ros(path):
    if in_ros_package(path):
        return
    bad = [(line, m) for line, m in imported_modules(path) if is_ros(m)]
    assert not bad, f"{path.relative_to(SRC)} imports ROS outside a ros/ subpackage: {bad}"


@pytest.mark.parametrize("path", modules(), ids=lambda p: p.relative_to(SRC).as_posix())
def test_ros_free_layers_never_import_cli_or_ros(path):
    layer = layer_of(path)
    sim_core = path.relative_to(SRC).parts[0] == "touch_sim_fr3" and not in_ros_package(path)
    if layer not in ROS_FREE_LAYERS and not sim_core:
        return
    upper = ("touch_localizer.cli", "touch_localizer.ros", "touch_sim_fr3.ros")
    bad = [(line, m) for line, m in imported_modules(path) if m.startswith(upper)]
    assert not bad, f"{path.relative_to(SRC)} (a ROS-free layer) imports {bad}"


@pytest.mark.parametrize("path", modules(), ids=lambda p: p.relative_to(SRC).as_posix())
def test_no_source_file_is_over_the_line_limit(path):
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(SRC)} has {n} lines (limit {MAX_LINES})"


def test_the_checker_sees_a_lazy_ros_import(tmp_path):
    # the walk must find imports inside functions too, or the rule above proves nothing
    pkg = tmp_path / "touch_localizer" / "core"
    pkg.mkdir(parents=True)
    f = pkg / "bad.py"
    f.write_text("def f():\n    from rclpy.node import Node\n    import geometry_msgs.msg\n")
    global SRC
    saved, SRC = SRC, tmp_path
    try:
        mods = [m for _, m in imported_modules(f)]
        assert any(is_ros(m) for m in mods) and "geometry_msgs.msg" in mods
        assert not in_ros_package(f) and layer_of(f) == "core"
    finally:
        SRC = saved
