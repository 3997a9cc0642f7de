"""Recovery from a fault: a sustained return of the measure that fits the fault, or null and why.

For each event (``docs/metrics.md``, "Fault recovery"), with w = k(``recovery_window``) ticks
and the event at tick e:

- the **measure** v_k fits the kind: ``links_fail`` H2 (the links carry the balancing);
  ``robot_fails`` and ``robot_joins`` the workloads' squared coefficient of variation over the
  working robots, CV^2 = H2 / (n_w Mbar^2) (H2 grows with each robot's share when the fleet
  shrinks; CV^2 does not); ``sensors_drop`` H2, against a baseline seen by the same sensors;
- the **baseline** b is the mean of v over the w ticks before e (fewer if the run is younger;
  none at tick 0). For ``sensors_drop`` it is rescaled to the sensors still reporting: times
  H2 of the last cells before the drop as the surviving sensors see them over H2 of the same
  cells as all the sensors did (dropping 30 % of the gas lowers H2 by itself);
- the **level** L_k is the mean of v over the ticks max(e, k - w + 1) .. k (never before e);
- the **band** is L_k <= ``recovery_factor`` x b;
- the **recovery time** is (k_r - e) dt, k_r the first tick from which L stays in the band to
  the end K, provided K - k_r >= k(``recovery_hold``). Otherwise it is None and
  ``recovery_reason`` says why (above the band at the end; back for less than the hold; no
  baseline).

Plain numpy.
"""

from __future__ import annotations

from array import array
from collections import deque
from typing import TYPE_CHECKING, Any

import numpy as np

from masnet_mj import metrics
from masnet_mj.schedule import tick_of

if TYPE_CHECKING:
    from masnet_mj.faults import FaultSchedule
    from masnet_mj.scenario.fault_config import FaultConfig
    from masnet_mj.tick import TickState

#: The measure each kind of fault is judged by (see the module docstring).
MEASURES = {
    "links_fail": "h2",
    "robot_fails": "workload_cv2",
    "robot_joins": "workload_cv2",
    "sensors_drop": "h2_same_sensors",
}


def workload_cv2(masses: np.ndarray, working: np.ndarray | None) -> float:
    """The working robots' workloads' squared coefficient of variation, H2 / (n_w Mbar^2).

    Args:
        masses: M_i. Shape (n,) [density m^2].
        working: Shape (n,) bool, or None: every robot works.

    Returns:
        CV^2 >= 0 (dimensionless); 0 when the working robots hold no gas at all (0/0: nobody
        is less balanced than anybody), or when none works.
    """
    m = masses if working is None else masses[working]
    if len(m) == 0:
        return 0.0
    mean = float(np.add.reduce(m)) / len(m)
    if mean <= 0.0:
        return 0.0
    return metrics.workload_imbalance(m) / (len(m) * mean * mean)


def settling(
    levels: np.ndarray, band: float, hold: int, period: float
) -> tuple[float | None, str | None]:
    """The recovery time of ``levels`` (from the event's tick on) into ``levels <= band``.

    Args:
        levels: L_e .. L_K. Shape (K - e + 1,).
        band: The band's upper edge.
        hold: Ticks the level must have stayed in the band before the end.
        period: Control period dt [s].

    Returns:
        (recovery time [s], None), or (None, the reason).
    """
    outside = np.flatnonzero(~(levels <= band))  # a NaN level is outside
    if len(outside) and outside[-1] == len(levels) - 1:
        return None, f"above the band ({band:.3g}) at the end of the run"
    first = int(outside[-1]) + 1 if len(outside) else 0
    stayed = len(levels) - 1 - first
    if stayed < hold:
        return None, (
            f"back in the band for the last {stayed * period:g} s only, "
            f"less than the hold ({hold * period:g} s)"
        )
    return first * period, None


class RecoveryMeter:
    """Per fault event: H1/H2 just after it, and its recovery (see the module docstring).

    Args:
        schedule: The run's schedule (its ``applied`` events are read as they happen).
        rate: Control rate [Hz].
    """

    def __init__(self, schedule: FaultSchedule, rate: float) -> None:
        self.schedule = schedule
        self.rate = rate
        self.seen = 0
        faults = [f for _, f in schedule.pending] + list(schedule.applied)
        longest = max((tick_of(f.recovery_window, rate) for f in faults), default=1)
        #: The last ticks' (H2, CV^2), for the baselines.
        self.history: deque[tuple[float, float]] = deque(maxlen=max(1, longest))
        #: The last tick's cells and readings, kept while a sensor drop is still to come.
        self.cells: tuple[np.ndarray, np.ndarray, np.ndarray | None] | None = None
        self.events: list[dict[str, Any]] = []
        #: Per event: the measure's values from its tick on (8 bytes a tick, as the series).
        self.values: list[array[float]] = []

    def __call__(self, state: TickState) -> None:
        h2 = state.h2
        cv2 = workload_cv2(state.partition.masses, state.working)
        for fault in self.schedule.applied[self.seen :]:
            self.events.append(self._event(fault, state))
            self.values.append(array("d"))
        self.seen = len(self.schedule.applied)
        for event, values in zip(self.events, self.values, strict=True):
            values.append(cv2 if event["measure"] == "workload_cv2" else h2)
        self.history.append((h2, cv2))
        if any(f.kind == "sensors_drop" for _, f in self.schedule.pending):
            working = None if state.working is None else state.working.copy()
            self.cells = (state.partition.assignment.copy(), state.readings.copy(), working)

    def _event(self, fault: FaultConfig, state: TickState) -> dict[str, Any]:
        measure = MEASURES[fault.kind]
        w = max(1, tick_of(fault.recovery_window, self.rate))
        before = list(self.history)[-w:]
        h2_before = float(np.mean([h for h, _ in before])) if before else float("nan")
        if measure == "workload_cv2":
            baseline = float(np.mean([c for _, c in before])) if before else float("nan")
        else:
            baseline = h2_before
        if measure == "h2_same_sensors" and before:
            baseline *= self._same_sensors_ratio()
        return {
            "kind": fault.kind,
            "time": state.time,
            "h1_after": state.h1,
            "h2_after": state.h2,
            "h2_before": h2_before,
            "measure": measure,
            "baseline": baseline,
            "recovery_factor": fault.recovery_factor,
            "recovery_window": fault.recovery_window,
            "recovery_hold": fault.recovery_hold,
            "recovery_time": None,
            "recovery_reason": None,
        }

    def _same_sensors_ratio(self) -> float:
        """H2 of the last cells before a drop as the sensors still reporting see them, over H2
        of the same cells as the sensors that reported then did."""
        if self.cells is None:
            return 1.0
        assignment, readings, working = self.cells
        n = len(self.schedule.working)
        now = np.bincount(assignment, readings * self.schedule.reporting, minlength=n)
        then = np.bincount(assignment, readings, minlength=n)
        if working is not None:
            now, then = now[working], then[working]
        h2_then = metrics.workload_imbalance(then)
        # (The bincounts leave out Delta A: it cancels in the ratio.) Equal workloads before
        # the drop (H2 0) give no ratio: the baseline stays the window's mean.
        return metrics.workload_imbalance(now) / h2_then if h2_then > 0.0 else 1.0

    def summary(self) -> dict[str, Any]:
        """``fault_events``: per event its kind, time, H1/H2 just after, ``h2_before`` (mean
        over the window before), the ``measure`` and its ``baseline``, the recovery keys,
        ``recovery_time`` [s] (None: not recovered) and ``recovery_reason`` (None: recovered),
        ``left_band`` (whether the level ever left the band), ``peak_ratio`` and
        ``final_ratio`` (the level's largest and last over the baseline)."""
        period = 1.0 / self.rate
        for event, values in zip(self.events, self.values, strict=True):
            fault_window = max(1, tick_of(event["recovery_window"], self.rate))
            levels = _trailing_mean(np.frombuffer(values, dtype=float), fault_window)
            b = event["baseline"]
            event["peak_ratio"] = _ratio(float(np.max(levels)), b) if len(levels) else None
            event["final_ratio"] = _ratio(float(levels[-1]), b) if len(levels) else None
            if not np.isfinite(b):
                event["recovery_time"] = None
                event["recovery_reason"] = "no tick before the event to take a baseline from"
                event["left_band"] = None
                continue
            band = event["recovery_factor"] * b
            hold = tick_of(event["recovery_hold"], self.rate)
            # A recovery time of 0 either way: left_band tells a dip from no effect at all.
            event["left_band"] = bool(np.any(~(levels <= band)))
            event["recovery_time"], event["recovery_reason"] = settling(levels, band, hold, period)
        return {"fault_events": self.events}


def _trailing_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Mean of each value and up to window - 1 before it (fewer at the start). Shape kept."""
    total = np.cumsum(np.concatenate(([0.0], values)))
    k = np.arange(1, len(values) + 1)
    start = np.maximum(0, k - window)
    return (total[k] - total[start]) / (k - start)


def _ratio(value: float, baseline: float) -> float | None:
    """value / baseline, None when the baseline is 0 or unknown."""
    return value / baseline if np.isfinite(baseline) and baseline > 0.0 else None


__all__ = ["MEASURES", "RecoveryMeter", "settling", "workload_cv2"]
