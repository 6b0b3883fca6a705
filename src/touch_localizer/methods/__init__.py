"""Search methods behind one interface (docs/ARCHITECTURE.md, "Method interface").

To add a method, add ONE line to :data:`REGISTRY`: ``"name": "module.path:ClassName"``.
Its class subclasses :class:`~touch_localizer.methods.base.Method`; ``make_method`` passes the
map and the keyword parameters to its constructor. ``touch-bench`` and the localizer node
pick it up by name.

Parameters (keyword arguments; lengths in m). All: ``max_touches`` (100), ``base_height_known``
(True; only alg2 works without), ``seed`` (None).

=====================  ==================================================================
alg1                   (none)
alg2                   ``explore``: "random_aim" (default: the goal seen from a random
                       hypothesis until the base height is resolved) or "random" (uniform
                       over the search area, the paper's literal rule)
probabilistic          ``n_d`` (20) length bins, ``sigma_d`` (None: ``sigma_rel`` x |d|),
                       ``sigma_rel`` (0.1), ``floor`` (1e-3) likelihood of an inconsistent
                       touch, ``epsilon`` (0.01): candidate area holds 1 - epsilon
spiral_registration    ``pitch`` (goal width), ``delta_min`` (0.001) path between belief
                       updates, ``chunk`` (0.02) path per sweep, ``sample_spacing`` (0.0005),
                       ``n_d`` (5), ``sigma_d``, ``sigma_rel``, ``floor``, ``epsilon``
random                 ``spacing`` (0.0002) grid over the search area
spiral                 ``pitch`` and ``step`` (goal width / sqrt 2), ``sweep`` (False: discrete
                       touches; True: one continuous sweep), ``sample_spacing`` (0.0005)
=====================  ==================================================================
"""

from __future__ import annotations

import importlib
import inspect

from touch_localizer.methods.base import (
    SWEEP,
    TOUCH,
    Method,
    TouchOutcome,
    TouchRecord,
    TouchRequest,
)
from touch_localizer.methods.infogain.method import yaw_variant

REGISTRY = {
    "alg1": "touch_localizer.methods.alg1:Alg1",
    "alg2": "touch_localizer.methods.alg2:Alg2",
    "probabilistic": "touch_localizer.methods.probabilistic:Probabilistic",
    "spiral_registration": "touch_localizer.methods.spiral_registration:SpiralRegistration",
    "random": "touch_localizer.methods.baselines:RandomSearch",
    "spiral": "touch_localizer.methods.baselines:SpiralSearch",
    "infogain": "touch_localizer.methods.infogain.method:InfoGain",
}

#: Method names in a stable order (the paper's methods, then the baselines, then additions).
METHOD_NAMES = tuple(REGISTRY)


def method_class(name: str):
    """The class registered under ``name``; ValueError listing the valid names otherwise."""
    if name not in REGISTRY:
        raise ValueError(f"unknown method {name!r}; valid methods: {', '.join(REGISTRY)}")
    module, cls = REGISTRY[name].split(":")
    return getattr(importlib.import_module(module), cls)


def make_method(name: str, region_map, **params) -> Method:
    """Build method ``name`` for ``region_map``; ``params`` are its keyword parameters.

    Unknown names and parameters, and impossible values, raise ValueError naming the valid
    choices.
    """
    name, params = yaw_variant(name, params)  # alg1/probabilistic with an unknown yaw
    cls = method_class(name)
    try:
        return cls(region_map, **params)
    except TypeError as e:
        if "unexpected keyword" in str(e):
            valid = sorted(_params_of(cls))
            raise ValueError(
                f"method {name!r}: {e}; valid parameters: {', '.join(valid)}"
            ) from None
        raise


def _params_of(cls) -> set:
    names = set()
    for c in cls.__mro__:
        if c is object:
            continue
        sig = inspect.signature(c.__init__)
        names |= {
            p.name
            for p in sig.parameters.values()
            if p.kind == p.KEYWORD_ONLY
            or (p.kind == p.POSITIONAL_OR_KEYWORD and p.name not in ("self", "region_map"))
        }
    return names


__all__ = [
    "METHOD_NAMES",
    "REGISTRY",
    "Method",
    "TouchOutcome",
    "TouchRecord",
    "TouchRequest",
    "SWEEP",
    "TOUCH",
    "make_method",
    "method_class",
]
