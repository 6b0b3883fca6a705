"""A stand-in for a Localize result as sim_worker.judge_run reads it (shared by the tests)."""

from types import SimpleNamespace


def localize_result(xy, success=True, message="hole found after 5 touches"):
    point = SimpleNamespace(x=float(xy[0]), y=float(xy[1]), z=0.0)
    return SimpleNamespace(
        success=success,
        hole_position=SimpleNamespace(point=point),
        touches=5,
        message=message,
    )
