"""The guarded touch at rest: holding a setpoint, the tare and the wrench's noise it measures.

``AtRest`` is mixed into ``guarded_touch.GuardedTouch`` and uses its robot, motion config,
control period and ``cycle``. The noise check raises ``TouchFault`` with a one-line reason.
"""

from __future__ import annotations

import numpy as np

from touch_localizer.executor.result import TouchFault

#: a force threshold must be this many times the wrench's noise (std at rest): with
#: Gaussian noise a debounced trigger on noise alone then needs several samples in a row
#: past 3 standard deviations (p = 0.0013 each)
NOISE_FACTOR = 3.0
#: a tare that lacks wrench samples goes on for at most this many times tare_time
TARE_STRETCH = 4


class AtRest:
    """Settle, tare and the noise check of a touch (see the module docstring)."""

    def idle(self, duration: float) -> None:
        """Hold the current setpoint for ``duration`` s of robot time: round(duration / dt)
        cycles (the sim; unstamped feedback), fewer when a streamed robot's run late."""
        t_end = self._sample_time() + duration - 0.5 * self.dt
        for _ in range(int(round(duration / self.dt))):
            if self._sample_time() >= t_end:
                break
            self.cycle()

    def settle(self, duration: float) -> None:
        """Hold the setpoint after a move until the tip has stayed within
        ``settle_tolerance`` of it for ``settle_hold`` (at rest: the tare needs it so), at
        most ``duration`` s of robot time; without a tolerance the whole ``duration``."""
        m = self.motion
        if m.settle_tolerance <= 0:
            self.idle(duration)
            return
        t_end = self._sample_time() + duration - 0.5 * self.dt
        n_hold = max(1, int(round(m.settle_hold / self.dt)))
        held = 0
        for _ in range(int(round(duration / self.dt))):
            if self._sample_time() >= t_end:
                break
            self.cycle()
            ok = float(np.linalg.norm(self.tracking_error)) < m.settle_tolerance
            held = held + 1 if ok else 0
            if held >= n_hold:
                break

    def fresh_wrench_samples(self) -> np.ndarray:
        """(k, 6) the wrench samples that arrived for the last cycle (ToolRobot)."""
        samples = getattr(self.robot, "wrench_samples", None)
        return samples() if samples is not None else self.robot.wrench().reshape(1, 6)

    def do_tare(self, a=None) -> None:
        """Average the wrench at rest for tare_time; the spread along the approach ``a`` (if
        given) of the samples that arrived meanwhile is the wrench's noise (``noise``, N std).

        The samples, not the cycles' wrenches: a cycle that got none repeats the last one.
        A best-effort wrench topic on a loaded machine loses samples, and a handful of
        close ones under-read a 2 N RMS noise as under 0.17 N (a 0.5 N threshold then passed
        check_noise and triggered in free air). So the tare goes on until half a sample per
        cycle has come, up to ``TARE_STRETCH`` x tare_time, and faults if they do not."""
        n = max(1, int(round(self.motion.tare_time / self.dt)))
        need = max(2, n // 2) if a is not None and n > 1 else 0
        wrenches, fresh = [], []
        while len(wrenches) < n or (len(fresh) < need and len(wrenches) < TARE_STRETCH * n):
            self.cycle()
            wrenches.append(self.robot.wrench())
            fresh.extend(self.fresh_wrench_samples())
        self.tare = np.mean(wrenches, axis=0)
        if a is None:
            return
        if len(fresh) < need:
            raise TouchFault(
                f"the wrench came too rarely to measure its noise at rest: {len(fresh)} "
                f"samples in {len(wrenches)} control cycles (at least {need}); is the wrench "
                f"topic publishing at feedback_rate, and is this machine keeping up?"
            )
        along = np.asarray(fresh)[:, :3] @ np.asarray(a, dtype=float)
        self.noise = float(np.std(along)) if len(along) > 1 else 0.0

    def check_noise(self, force_threshold: float) -> None:
        """A threshold within the wrench's noise at rest (``NOISE_FACTOR`` x its std at the
        tare) would trigger on the noise in free air: FAULT before the descent."""
        floor = NOISE_FACTOR * self.noise
        if force_threshold < floor:
            raise TouchFault(
                f"force_threshold {force_threshold:g} N is within the wrench's noise at rest "
                f"(std {self.noise:.2f} N along the approach over the tare): raise "
                f"force_threshold to at least {floor:.2f} N ({NOISE_FACTOR:g} x the noise)"
            )
