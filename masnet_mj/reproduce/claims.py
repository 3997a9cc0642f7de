"""The paper's seven claims, each measured over seeds and judged by a stated criterion.

Every claim is a function of the study's runs (variant -> run folders in seed order, the same
seeds for every variant, so that runs pair by seed) returning a :class:`Claim`. A claim passes
only on what it says: a seed meets it when it meets *every* part of its criterion, and the
verdict is computed from the fraction of seeds that do (:attr:`Claim.met`): at least
:data:`REPRODUCED` -> reproduced; at least :data:`PARTLY` -> partly; otherwise not
reproduced. The fractions per part are reported beside, never decide alone (before, a claim
whose part (a) held on 95 % of the seeds and part (b) on none was "partly").
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from masnet_mj.plots.folders import RunData
from masnet_mj.reproduce import measures

REPRODUCED = 0.9
PARTLY = 0.5
Runs = dict[str, list[RunData]]


@dataclass(frozen=True)
class Claim:
    """One row of the report.

    Attributes:
        key: ``C1`` .. ``C7``.
        statement: What the paper says, with its figures.
        measured: The measured medians and spreads over seeds, as text.
        criterion: The criterion applied to each seed, as text.
        parts: Per part of the criterion, whether each seed meets it (seeds in order).
        values: The per-seed values behind ``measured``, by name, for the figures.
    """

    key: str
    statement: str
    measured: str
    criterion: str
    parts: tuple[tuple[bool, ...], ...]
    values: dict[str, list[float]]

    @property
    def fractions(self) -> tuple[float, ...]:
        """The fraction of seeds meeting each part of the criterion."""
        return tuple(_fraction(part) for part in self.parts)

    @property
    def met(self) -> float:
        """The fraction of seeds meeting every part of the criterion at once."""
        if not self.parts:
            return 0.0
        return _fraction([all(seed) for seed in zip(*self.parts, strict=True)])

    @property
    def verdict(self) -> str:
        """reproduced / partly / not reproduced, from :attr:`met`."""
        return verdict(self.met)


def verdict(met: float) -> str:
    """The verdict for this fraction of seeds meeting a whole criterion (every part)."""
    if met >= REPRODUCED:
        return "reproduced"
    if met >= PARTLY:
        return "partly"
    return "not reproduced"


def spread(values: Sequence[float], fmt: str = ".3g") -> str:
    """``median [q1, q3]`` of ``values``."""
    q1, med, q3 = np.nanpercentile(np.asarray(values, dtype=float), [25, 50, 75])
    return f"{med:{fmt}} [{q1:{fmt}}, {q3:{fmt}}]"


def _fraction(flags: Sequence[bool]) -> float:
    """The share of True in ``flags``; 0 for none (no seed meets a claim with no seeds)."""
    return float(np.mean(flags)) if len(flags) else 0.0


def _final(run: RunData, name: str) -> float:
    return float(run.summary[name])


def c1_cvt_converges(runs: Runs) -> Claim:
    """CVT: the mean distance to the centroids falls to near zero."""
    final = [float(r.metrics["mean_centroid_distance"][-1]) for r in runs["cvt"]]
    first = [float(r.metrics["mean_centroid_distance"][0]) for r in runs["cvt"]]
    ok = [f < 0.01 and f < 0.1 * s for f, s in zip(final, first, strict=True)]
    return Claim(
        "C1",
        "Algorithm 1 (CVT) converges: the robots' mean distance to their cells' centroids "
        "goes to zero (Fig. 2).",
        f"final mean distance to centroid {spread(final)} m (initial {spread(first)} m)",
        "final distance < 0.01 m (1 % of the arena) and < 10 % of the initial one",
        (tuple(ok),),
        {"final distance to centroid [m]": final},
    )


def c2_cvt_unbalanced(runs: Runs) -> Claim:
    """CVT leaves idle robots."""
    idle = [measures.idle_robots(measures.tail_workloads(r.workloads())) for r in runs["cvt"]]
    h2 = [_final(r, "h2_tail_mean") for r in runs["cvt"]]
    return Claim(
        "C2",
        "With CVT the workload stays unbalanced: some robots are idle, with (almost) no "
        "workload (Fig. 4).",
        f"idle robots {spread(idle)} of 12; H2 tail mean {spread(h2)}",
        f"at least one robot with tail-mean workload < {measures.IDLE_FRACTION:.0%} of the mean",
        (tuple(k >= 1 for k in idle),),
        {"idle robots (CVT)": [float(k) for k in idle]},
    )


def _ratio_claim(runs: Runs, metric: str, key: str, statement: str) -> Claim:
    ratio = [
        _final(c, metric) / _final(b, metric)
        for c, b in zip(runs["consensus"], runs["cvt"], strict=True)
    ]
    return Claim(
        key,
        statement,
        f"{metric} consensus / CVT, paired by seed: {spread(ratio)}",
        "ratio < 1 (consensus lower than CVT with the same seed)",
        (tuple(r < 1 for r in ratio),),
        {f"{metric} consensus / CVT": ratio},
    )


def c3_consensus_lowers_h2(runs: Runs) -> Claim:
    """Consensus lowers H2."""
    return _ratio_claim(
        runs, "h2_tail_mean", "C3",
        "Algorithm 2 (workload consensus) lowers the workload imbalance H2 (Fig. 6).",
    )  # fmt: skip


def c4_consensus_lowers_h1(runs: Runs) -> Claim:
    """Consensus lowers H1 as well."""
    return _ratio_claim(
        runs, "h1_tail_mean", "C4",
        "Algorithm 2 lowers the information uncertainty H1 as well (Fig. 5).",
    )  # fmt: skip


def c5_moving_sources_shared(runs: Runs) -> Claim:
    """Moving sources: nobody idle, about three robots per source."""
    idle, spreads = [], []
    for run in runs["dynamic"]:
        idle.append(measures.idle_robots(measures.tail_workloads(run.workloads())))
        traj = run.trajectories
        counts = measures.robots_per_source(traj["positions"][-1], traj["sources"][-1])
        spreads.append((int(counts.min()), int(counts.max())))
    ok_idle = [k == 0 for k in idle]
    ok_three = [lo >= 2 and hi <= 4 for lo, hi in spreads]
    return Claim(
        "C5",
        "With moving (evasive) sources every robot shares the work, about three robots "
        "per source (Figs. 7-8).",
        f"idle robots {spread(idle)}; fewest robots at a source {spread([s[0] for s in spreads])},"
        f" most {spread([s[1] for s in spreads])}",
        "(a) no idle robot over the tail; (b) every source the nearest of 2 to 4 robots at the end",
        (tuple(ok_idle), tuple(ok_three)),
        {
            "idle robots (moving sources)": [float(k) for k in idle],
            "fewest robots at a source": [float(s[0]) for s in spreads],
            "most robots at a source": [float(s[1]) for s in spreads],
        },
    )


def c6_exact_same_but_slower(runs: Runs) -> Claim:
    """The exact-boundary method reaches the same configuration, at a higher cost."""
    pairs = list(zip(runs["cvt-exact"], runs["cvt"], strict=True))
    distance = [
        measures.matched_distance(
            np.asarray(e.summary["positions_final"]), np.asarray(d.summary["positions_final"])
        )
        for e, d in pairs
    ]
    cost = [_final(e, "wall_time_s") / _final(d, "wall_time_s") for e, d in pairs]
    return Claim(
        "C6",
        "The exact-boundary method (CVT over exact Voronoi cells) reaches the same "
        "configuration as the discrete one and costs more computing time.",
        f"matched distance between final configurations {spread(distance)} m; wall time "
        f"exact / discrete {spread(cost)}",
        "(a) matched mean distance < 0.02 m; (b) wall-time ratio > 1",
        (tuple(d < 0.02 for d in distance), tuple(c > 1 for c in cost)),
        {"final configurations apart [m]": distance, "wall time exact / discrete": cost},
    )


def c7_complete_graph_oscillates(runs: Runs) -> Claim:
    """A complete graph makes the robots oscillate; the BA graph does not."""
    speed: dict[str, list[float]] = {"consensus": [], "complete-graph": []}
    switches: dict[str, list[float]] = {"consensus": [], "complete-graph": []}
    for variant in speed:
        for run in runs[variant]:
            traj = run.trajectories
            speed[variant].append(measures.tail_speed(traj["t"], traj["positions"]))
            switches[variant].append(measures.mode_switch_rate(traj["t"], traj["modes"]))
    ratio = [c / max(b, 1e-12) for c, b in zip(speed["complete-graph"], speed["consensus"],
                                                strict=True)]  # fmt: skip
    more = [c > b for c, b in zip(switches["complete-graph"], switches["consensus"], strict=True)]
    return Claim(
        "C7",
        "With a complete graph the robots oscillate; with the BA graph they do not.",
        f"tail speed BA {spread(speed['consensus'])} m/s, "
        f"complete {spread(speed['complete-graph'])} m/s (ratio {spread(ratio)}); "
        "mode switches per robot per second BA "
        f"{spread(switches['consensus'])}, complete {spread(switches['complete-graph'])}",
        "over the last 25 % of the run: (a) complete / BA mean speed > 2; (b) more mode "
        "switches with the complete graph",
        (tuple(r > 2 for r in ratio), tuple(more)),
        {"tail speed BA [m/s]": speed["consensus"],
         "tail speed complete [m/s]": speed["complete-graph"],
         "tail speed complete / BA": ratio,
         # The switches decide part (b): drawn beside the speeds.
         "mode switches BA [1/(robot s)]": switches["consensus"],
         "mode switches complete [1/(robot s)]": switches["complete-graph"]},
    )  # fmt: skip


CLAIMS: tuple[Callable[[Runs], Claim], ...] = (
    c1_cvt_converges,
    c2_cvt_unbalanced,
    c3_consensus_lowers_h2,
    c4_consensus_lowers_h1,
    c5_moving_sources_shared,
    c6_exact_same_but_slower,
    c7_complete_graph_oscillates,
)


def judge(runs: Runs) -> list[Claim]:
    """Every claim, in order."""
    return [claim(runs) for claim in CLAIMS]


__all__ = ["CLAIMS", "Claim", "judge", "spread", "verdict"]
