"""Checks that involve several keys: within one section, and across sections.

Each config dataclass calls its section's check from ``__post_init__``, after
:func:`~masnet_mj.scenario.values.check_fields` has checked every value on its own; checks that
span sections (the robot count the graph needs, kd with mink, and everything measured against
``arena.size``: positions in the arena, source margins, the start box) run in
``Scenario.__post_init__``; they name the section whose key is at fault.
A failure raises :class:`~masnet_mj.exceptions.ScenarioError` whose source is the class being
built and whose key is the one to change.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NoReturn

from masnet_mj.exceptions import ScenarioError
from masnet_mj.gas_stability import stability_number
from masnet_mj.scenario.algorithms import algorithm_names, algorithm_traits
from masnet_mj.scenario.arena import ROBOT_RADIUS, hull_in_arena, hull_region, in_arena
from masnet_mj.scenario.values import public_fields

if TYPE_CHECKING:
    from masnet_mj.scenario.config import (
        ControlConfig,
        NetworkConfig,
        PolicyConfig,
        RobotConfig,
        Scenario,
        SourceConfig,
    )


def _fail(source: object, key: str, reason: str, related: tuple[str, ...] = ()) -> NoReturn:
    raise ScenarioError(type(source).__name__, key, reason, related)


def check_sources(s: SourceConfig) -> None:
    """Per-source plumes match the sources."""
    n_sources = len(s.positions)
    for key in ("amplitudes", "decays"):
        values = getattr(s, key)
        if values is not None and len(values) != n_sources:
            _fail(
                s,
                f"sources.{key}",
                f"has {len(values)} values for {n_sources} sources",
                ("sources.positions",),
            )


def check_source_margin(s: SourceConfig, size: float) -> None:
    """Moving sources keep ``sources.margin`` off the walls of the arena of side ``size`` [m]."""
    if s.margin * 2 >= size:
        _fail(s, "sources.margin", "leaves no room for the sources")
    if s.motion != "static":
        lo, hi = s.margin, size - s.margin
        for i, (x, y) in enumerate(s.positions):
            if not (lo <= x <= hi and lo <= y <= hi):
                _fail(
                    s,
                    "sources.positions",
                    f"source {i} at ({x}, {y}) is closer than sources.margin to a wall",
                    ("sources.margin", "sources.motion"),
                )


def check_robots(r: RobotConfig) -> None:
    """Given positions match the count and do not overlap; the start box is ordered."""
    if r.positions is not None:
        _check_positions(r)
    (x0, y0), (x1, y1) = r.start_box
    if not (x0 < x1 and y0 < y1):
        _fail(r, "robots.start_box", "must be [[xmin, ymin], [xmax, ymax]] with min < max")


def check_robots_fit(r: RobotConfig, size: float) -> None:
    """Given positions keep their hulls in the arena of side ``size`` [m]; else the start box
    holds ``count`` robots ``min_separation`` apart."""
    if r.positions is None:
        _check_start_box_fits(r, size)
        return
    for i, (x, y) in enumerate(r.positions):
        if not hull_in_arena((x, y), size):
            _fail(
                r, "robots.positions", f"robot {i} at ({x}, {y}) leaves its hull outside the arena"
            )


def _check_positions(r: RobotConfig) -> None:
    assert r.positions is not None
    if len(r.positions) != r.count:
        _fail(
            r,
            "robots.positions",
            f"has {len(r.positions)} positions for robots.count = {r.count}",
            ("robots.count",),
        )
    for i in range(r.count):
        for j in range(i):
            (xi, yi), (xj, yj) = r.positions[i], r.positions[j]
            if math.hypot(xi - xj, yi - yj) < 2 * ROBOT_RADIUS:
                _fail(r, "robots.positions", f"robots {j} and {i} overlap")


def _check_start_box_fits(r: RobotConfig, size: float) -> None:
    (bx0, by0), (bx1, by1) = hull_region(r.start_box, size)
    width, height = bx1 - bx0, by1 - by0
    if width <= 0 or height <= 0:
        _fail(r, "robots.start_box", "leaves no room for a hull inside the arena")
    if r.min_separation < 2 * ROBOT_RADIUS:
        _fail(r, "robots.min_separation", f"must be at least the hull diameter {2 * ROBOT_RADIUS}")
    # Random sequential placement jams near 55 % cover of discs of diameter
    # min_separation over the box grown by half a disc each side; ask for at most 50 %.
    # (Written as ratios to d so that a huge d cannot overflow d * d.)
    d = r.min_separation
    fits = 0.5 * ((width + d) / d) * ((height + d) / d) * 4 / math.pi
    if r.count > fits:
        _fail(
            r,
            "robots.min_separation",
            f"{r.count} robots {r.min_separation} m apart do not fit in robots.start_box",
            ("robots.count", "robots.start_box"),
        )


def check_control(c: ControlConfig) -> None:
    """The control period is a whole number (>= 1) of physics steps."""
    product = c.rate * c.timestep
    # Both are positive, but their product can underflow to 0 (rate = timestep = 1e-200); the
    # ratio is then infinite and certainly not whole.
    ratio = 1.0 / product if product > 0 else math.inf
    # The ratio of decimal inputs is whole only up to rounding, hence the relative tolerance.
    if not math.isfinite(ratio) or ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
        _fail(
            c,
            "control.timestep",
            f"the control period 1/{c.rate:g} s is not a whole number of "
            f"{c.timestep:g} s physics steps",
            ("control.rate",),
        )


def check_policy(p: PolicyConfig) -> None:
    """A Barabasi-Albert graph, if the policy uses one, can be grown with ``ba_edges``."""
    # networkx grows the Barabasi-Albert graph from a complete graph of 3 nodes.
    if _uses_ba_graph(p) and p.ba_edges > 3:
        _fail(
            p,
            "policy.ba_edges",
            "must be at most 3 (the seed graph has 3 nodes)",
            ("policy.algorithm", "policy.graph"),
        )


def check_in_arena(section: object, prefix: str, size: float) -> None:
    """Every point of ``section``'s ``in_arena`` fields lies in [0, size]^2.

    Args:
        section: A config dataclass (``SourceConfig``, ``RobotConfig``); named in the error.
        prefix: Its table's name (``"sources"``), for the dotted key.
        size: Side of the arena [m].
    """
    for fld in public_fields(type(section)):
        value = getattr(section, fld.name)
        if not fld.metadata.get("in_arena") or value is None:
            continue
        for i, point in enumerate(value):
            if not in_arena(point, size):
                _fail(
                    section,
                    f"{prefix}.{fld.name}[{i}]",
                    f"({point[0]}, {point[1]}) is outside the arena [0, {size:g}]^2",
                )


def check_scenario(s: Scenario) -> None:
    """Checks across sections: positions against the arena, robots for the graph, kd for
    mink, the decision period."""
    size = s.arena_size
    check_in_arena(s.sources, "sources", size)
    check_in_arena(s.robots, "robots", size)
    check_source_margin(s.sources, size)
    check_robots_fit(s.robots, size)
    if _uses_ba_graph(s.policy) and s.robots.count < 4:
        _fail(
            s,
            "robots.count",
            "the Barabasi-Albert graph needs at least 4 robots",
            ("policy.algorithm", "policy.graph"),
        )
    if s.safety.mode == "mink" and s.control.kd <= 0:
        # The PD law follows mink's reference velocity through kd; with kd = 0 nothing brakes.
        _fail(s, "control.kd", "must be positive with safety.mode = 'mink'", ("safety.mode",))
    check_decision_period(s)


def check_decision_period(s: Scenario) -> None:
    """The decision period is a whole number of control periods, and has a choice to keep."""
    period = s.policy.decision_period
    if period > 0 and s.policy.encroach == "expected":
        # The expected rule draws no mode or leader, so there is no choice to keep.
        _fail(
            s,
            "policy.decision_period",
            "must be 0 with policy.encroach = 'expected' (it makes no choice to keep)",
            ("policy.encroach",),
        )
    if period > 0 and not _whole_multiple(period * s.control.rate):
        _fail(
            s,
            "policy.decision_period",
            f"{period:g} s is not a whole number of control periods (1/{s.control.rate:g} s)",
            ("control.rate",),
        )


def check_gas(s: Scenario) -> None:
    """The evolving gas lives on the sensor grid, and its explicit step is stable."""
    g = s.gas
    if g.model == "analytic":
        return
    if algorithm_traits(s.policy.algorithm).needs_plumes:
        _fail(
            s,
            "policy.algorithm",
            f"{s.policy.algorithm!r} integrates the analytic plumes, so it needs "
            f"gas.model = 'analytic'",
            ("gas.model",),
        )
    if s.sensors.layout != "grid":
        _fail(s, "sensors.layout", f"must be 'grid' with gas.model = {g.model!r}", ("gas.model",))
    dt = 1.0 / s.control.rate
    h = s.arena_size / max(s.sensors.grid)
    number = stability_number(g.diffusion, g.wind, dt, h)
    if number > 1.0:
        key = "gas.wind" if g.wind != (0.0, 0.0) else "gas.diffusion"
        _fail(
            s,
            key,
            f"the explicit gas step is unstable: 4 D dt / h^2 + (|wx| + |wy|) dt / h = "
            f"{number:.3g} > 1 (dt = 1/control.rate = {dt:g} s, h = {h:g} m); lower "
            f"gas.diffusion or gas.wind, or raise control.rate",
            ("gas.diffusion", "gas.wind", "control.rate", "sensors.grid"),
        )


def check_faults(s: Scenario) -> None:
    """Each fault that names a robot names one of the scenario's."""
    for i, fault in enumerate(s.faults):
        if fault.robot is not None and fault.robot >= s.robots.count:
            _fail(
                s,
                f"faults[{i}].robot",
                f"is {fault.robot}, but there are {s.robots.count} robots (0 to "
                f"{s.robots.count - 1})",
                ("robots.count",),
            )


def check_network(n: NetworkConfig) -> None:
    """Eternal links limited by a range need the range."""
    if n.eternal_in_range and n.robot_range is None:
        _fail(
            n,
            "network.eternal_in_range",
            "limits the eternal links to network.robot_range, which is not set",
            ("network.robot_range",),
        )


def check_network_policy(s: Scenario) -> None:
    """A network that loses, delays or limits anything needs a policy that acts on what reached
    each robot; any other would silently decide from the truth."""
    if s.network.perfect or algorithm_traits(s.policy.algorithm).reads_network:
        return
    readers = [name for name in algorithm_names() if algorithm_traits(name).reads_network]
    _fail(
        s,
        "policy.algorithm",
        f"{s.policy.algorithm!r} decides from the true state, so it cannot run over a "
        f"[network] that loses, delays or limits anything. Available: {', '.join(readers)}",
        (
            "network.loss",
            "network.delay",
            "network.sensor_range",
            "network.robot_range",
            "network.link_loss",
        ),
    )


def _whole_multiple(ratio: float) -> bool:
    # The ratio of decimal inputs is whole only up to rounding, hence the relative tolerance.
    # The product of two large finite values can overflow to inf, which is not whole.
    return math.isfinite(ratio) and ratio >= 1 - 1e-9 and abs(ratio - round(ratio)) <= 1e-6 * ratio


def _uses_ba_graph(p: PolicyConfig) -> bool:
    return algorithm_traits(p.algorithm).uses_graph and p.graph == "ba"
