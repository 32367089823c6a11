"""Named reference motions, expanded into rows of the table (rest, ramp up, motion, ramp down,
rest). Each is one registered generator (``reference.generator.type``)."""

from __future__ import annotations

from typing import Literal

from snakectl.core.registry import register
from snakectl.core.spec import MAX_POSITION_M, MAX_SPEED, MAX_TIME_S, Spec, bounded

_Speed = bounded(0.0, MAX_SPEED)
_Seconds = bounded(0.0, MAX_TIME_S / 10)
_Pause = bounded(0.0, MAX_TIME_S / 10, lo_open=False)


class MotionSpec(Spec):
    """The settings every built-in motion shares (each uses those it needs)."""

    speed: _Speed = 0.4
    """Longitudinal speed, m/s, at most 100 (lateral speed for ``lateral_shift``; unused by
    ``turn_in_place``).
    """
    radius: bounded(0.0, MAX_POSITION_M) = 4.0
    """Radius of ``circle`` and ``figure_eight``, m, at most 1e6 (a full loop takes 2 pi radius / speed)."""
    rate: _Speed = 0.4
    """Turn rate of ``turn_in_place``, rad/s, at most 100."""
    duration: _Seconds = 40.0
    """Time at full speed, s, at most 1e6 (``figure_eight``: per loop, one each way)."""
    ramp: _Pause = 5.0
    """Linear ramp up and down, s, at most 1e6 (0: steps, i.e. torque impulses on a physical plant)."""
    rest: _Pause = 5.0
    """Rest before and after, s, at most 1e6."""

    def legs(self) -> list[tuple[float, float, float]]:
        """The body velocities (m/s, m/s, rad/s) held one after the other at full speed."""
        raise NotImplementedError

    def rows(self) -> list[dict]:
        """The table rows this motion stands for."""
        legs = self.legs()
        rows, t = [], 0.0
        zero = [0.0, 0.0, 0.0]

        def add(t0, dur, v, dv=zero):
            rows.append({"t0": t0, "t1": t0 + dur, "v": list(v), "dv_dt": list(dv)})
            return t0 + dur

        if self.rest > 0:
            t = add(t, self.rest, zero)
        first, last = legs[0], legs[-1]
        if self.ramp > 0:
            t = add(t, self.ramp, zero, [c / self.ramp for c in first])
        for leg in legs:
            t = add(t, self.duration, leg)
        if self.ramp > 0:
            t = add(t, self.ramp, last, [-c / self.ramp for c in last])
        if self.rest > 0:
            t = add(t, self.rest, zero)
        return rows


class StraightLineSpec(MotionSpec):
    """Forward along the x axis of g_r(0)."""

    type: Literal["straight_line"] = "straight_line"
    """``straight_line``: forward along x of g_r(0)."""

    def legs(self):
        return [(self.speed, 0.0, 0.0)]


class CircleSpec(MotionSpec):
    """Forward while turning at speed / radius."""

    type: Literal["circle"] = "circle"

    def legs(self):
        return [(self.speed, 0.0, self.speed / self.radius)]


class FigureEightSpec(MotionSpec):
    """One loop each way."""

    type: Literal["figure_eight"] = "figure_eight"

    def legs(self):
        w = self.speed / self.radius
        return [(self.speed, 0.0, w), (self.speed, 0.0, -w)]


class LateralShiftSpec(MotionSpec):
    """Sideways (to the right of g_r(0)), the motion a wheeled snake cannot make directly."""

    type: Literal["lateral_shift"] = "lateral_shift"

    def legs(self):
        return [(0.0, -self.speed, 0.0)]


class TurnInPlaceSpec(MotionSpec):
    """Rotation about the origin of g_r."""

    type: Literal["turn_in_place"] = "turn_in_place"

    def legs(self):
        return [(0.0, 0.0, self.rate)]


for _spec in (StraightLineSpec, CircleSpec, FigureEightSpec, LateralShiftSpec, TurnInPlaceSpec):
    _name = _spec.model_fields["type"].annotation.__args__[0]
    register("generator", _name, _spec, _spec.rows, summary=_spec.__doc__.splitlines()[0])

__all__ = [
    "CircleSpec",
    "FigureEightSpec",
    "LateralShiftSpec",
    "MotionSpec",
    "StraightLineSpec",
    "TurnInPlaceSpec",
]
