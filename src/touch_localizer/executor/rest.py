"""The guarded touch at rest: holding a setpoint, the tare and the wrench's noise it measures.

``AtRest`` is mixed into ``guarded_touch.GuardedTouch`` and uses its robot, motion config,
control period and ``cycle``. The noise check raises ``TouchFault`` with a one-line reason.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from touch_localizer.executor.result import TouchFault

#: a force threshold must be this many times the wrench's noise (std at rest): with
#: Gaussian noise a debounced trigger on noise alone then needs several samples in a row
#: past 3 standard deviations (p = 0.0013 each)
NOISE_FACTOR = 3.0
#: a tare that lacks wrench samples goes on for at most this many times the cycles it needs
TARE_STRETCH = 4
#: degrees of freedom the noise estimate waits for (samples at rest less one a tare). One
#: 10 ms tare at 250 Hz gives 2 samples: their spread under-read a 2 N RMS noise as under
#: 0.17 N in about 1 tare of 8, and a 0.5 N threshold passed the check. 21 samples a
#: correlation time apart (a 30 Hz low-pass's 5.3 ms: 250 Hz) read it within a factor 2;
#: at 1 kHz they span only 4 correlation times, and the later tares' samples make it up
NOISE_DOF = 20
#: degrees of freedom the pool keeps: the latest tares' (about 20 of 10 ms at 1 kHz)
NOISE_POOL_DOF = 200


class RestNoise:
    """The wrench's noise along the approach at rest, pooled over the latest tares: each
    tare adds its samples' squared deviations from their own mean (its tare), so a bias
    that differs between poses does not count as noise; the oldest tares drop out while
    the rest still hold ``NOISE_POOL_DOF`` degrees of freedom (the noise of the recent
    poses). Separate tares' samples are independent of each other's, so the pool gains
    what one short tare of a low-passed wrench cannot have."""

    def __init__(self):
        self._tares: deque[tuple[float, int]] = deque()  # (sum of squared deviations, dof)

    @property
    def dof(self) -> int:
        return sum(d for _, d in self._tares)

    @property
    def std(self) -> float:
        """N: the pooled standard deviation (0 before any tare with two samples)."""
        dof = self.dof
        return float(np.sqrt(sum(ss for ss, _ in self._tares) / dof)) if dof else 0.0

    def add(self, along: np.ndarray) -> None:
        """One tare's samples along the approach (N)."""
        if len(along) < 2:
            return
        self._tares.append((float(np.sum((along - along.mean()) ** 2)), len(along) - 1))
        while len(self._tares) > 1 and self.dof - self._tares[0][1] >= NOISE_POOL_DOF:
            self._tares.popleft()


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
        given) of the samples that arrived meanwhile adds to the wrench's noise (``noise``,
        N std, pooled over the latest tares: ``RestNoise``).

        The samples, not the cycles' wrenches: a cycle that got none repeats the last one.
        A best-effort wrench topic on a loaded machine loses samples, and a handful of
        close ones under-read a 2 N RMS noise as under 0.17 N (a 0.5 N threshold then passed
        check_noise and triggered in free air). So the tare goes on until half a sample per
        cycle has come and the pooled noise has ``NOISE_DOF`` degrees of freedom (the first
        touch's tare is the longer one), up to ``TARE_STRETCH`` x the cycles that takes at
        half a sample a cycle, and faults if they do not come."""
        n = max(1, int(round(self.motion.tare_time / self.dt)))
        need = self._samples_needed(n) if a is not None else 0
        wrenches, fresh = [], []
        cap = TARE_STRETCH * max(n, 2 * need)  # a topic at 1/8 of the cycles' rate still fits
        while len(wrenches) < n or (len(fresh) < need and len(wrenches) < cap):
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
        self.rest_noise.add(np.asarray(fresh)[:, :3] @ np.asarray(a, dtype=float))

    @property
    def noise(self) -> float:
        """N std of the wrench along the approach at rest (``rest_noise``, pooled)."""
        return self.rest_noise.std

    def _samples_needed(self, n: int) -> int:
        """Samples a tare of n cycles waits for: half a sample a cycle (a topic that loses
        samples), and as many as the pooled noise lacks of NOISE_DOF (plus the tare's own
        mean)."""
        rate = max(2, n // 2) if n > 1 else 0
        return max(rate, NOISE_DOF - self.rest_noise.dof + 1)

    def check_noise(self, force_threshold: float) -> None:
        """A threshold within the wrench's noise at rest (``NOISE_FACTOR`` x its std at the
        tare) would trigger on the noise in free air: FAULT before the descent."""
        floor = NOISE_FACTOR * self.noise
        if force_threshold < floor:
            raise TouchFault(
                f"force_threshold {force_threshold:g} N is within the wrench's noise at rest "
                f"(std {self.noise:.2f} N along the approach over the latest tares): raise "
                f"force_threshold to at least {floor:.2f} N ({NOISE_FACTOR:g} x the noise)"
            )
