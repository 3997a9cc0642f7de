"""``report.md`` of a study: one row per claim, and its figures beside it."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from matplotlib.figure import Figure

from masnet_mj.exceptions import FolderError
from masnet_mj.plots import style
from masnet_mj.plots.configuration import configuration_figure
from masnet_mj.plots.folders import RunData
from masnet_mj.plots.panels import Criterion, quantity_panels_figure
from masnet_mj.plots.run_figures import (
    centroid_distance_figure,
    overlay_figure,
    workloads_figure,
)
from masnet_mj.reproduce.claims import Claim, Runs, judge
from masnet_mj.reproduce.study import VARIANTS

#: The figures each claim's row links to (file stems under ``figures/``).
CLAIM_FIGURES = {
    "C1": ["fig2_centroid_distance", "values_c1"],
    "C2": ["fig4_cvt_configuration", "fig4_cvt_workloads", "values_c2"],
    "C3": ["fig5_6_h1_h2", "ratios_c3"],
    "C4": ["ratios_c4"],
    "C5": ["fig7_dynamic_configuration", "fig8_dynamic_workloads", "values_c5"],
    "C6": ["values_c6"],
    "C7": ["values_c7"],
}


#: The criterion lines of the per-claim figures: claim -> quantity (a key of its
#: ``Claim.values``) -> where the line is and what it says. The numbers are the criteria of
#: :mod:`masnet_mj.reproduce.claims` (a test checks that every quantity named here exists).
CRITERIA: dict[str, dict[str, Criterion]] = {
    "C1": {"final distance to centroid [m]": Criterion(0.01, "C1: < 0.01 m")},
    "C2": {"idle robots (CVT)": Criterion(1, "C2: at least 1")},
    "C3": {"h2_tail_mean consensus / CVT": Criterion(1, "C3: < 1")},
    "C4": {"h1_tail_mean consensus / CVT": Criterion(1, "C4: < 1")},
    "C5": {
        "idle robots (moving sources)": Criterion(0, "C5 (a): none"),
        "fewest robots at a source": Criterion(2, "C5 (b): at least 2"),
        "most robots at a source": Criterion(4, "C5 (b): at most 4"),
    },
    "C6": {
        "final configurations apart [m]": Criterion(0.02, "C6 (a): < 0.02 m"),
        "wall time exact / discrete": Criterion(1, "C6 (b): > 1"),
    },
    "C7": {"tail speed complete / BA": Criterion(2, "C7 (a): > 2")},
}


def _claim_stem(claim: Claim) -> str:
    prefix = "ratios" if claim.key in ("C3", "C4") else "values"
    return f"{prefix}_{claim.key.lower()}"


def claim_figure(claim: Claim, seeds: int) -> Figure:
    """The per-seed values of a claim, one panel per unit, with its criterion lines."""
    title = f"{claim.key}: per-seed values ({seeds} seeds), {claim.verdict}"
    return quantity_panels_figure(claim.values, title, CRITERIA.get(claim.key))


def study_figures(runs: Runs, claims: list[Claim]) -> dict[str, Figure]:
    """The report's figures by file stem: the first seed's runs and the per-seed values."""
    first = {variant: found[0] for variant, found in runs.items()}
    figures = {
        "fig2_centroid_distance": centroid_distance_figure(
            first["cvt"], CRITERIA["C1"]["final distance to centroid [m]"]
        ),
        "fig4_cvt_configuration": configuration_figure(first["cvt"]),
        "fig4_cvt_workloads": workloads_figure(first["cvt"]),
        "fig5_6_h1_h2": overlay_figure([first["cvt"], first["consensus"]]),
        "fig7_dynamic_configuration": configuration_figure(first["dynamic"]),
        "fig8_dynamic_workloads": workloads_figure(first["dynamic"]),
    }
    seeds = len(runs["cvt"])
    for claim in claims:
        figures[_claim_stem(claim)] = claim_figure(claim, seeds)
    return figures


def write_figures(runs: Runs, claims: list[Claim], out: Path) -> list[Path]:
    """The report's PNG figures under ``out/figures`` (:func:`study_figures`)."""
    written = []
    for stem, fig in study_figures(runs, claims).items():
        written += style.save(fig, out / "figures", stem)
    return written


def study_runs(out: Path, seeds: Sequence[int]) -> Runs:
    """The run folders of a study under ``out/runs``, by variant, in seed order."""
    return {
        variant: [RunData(out / "runs" / f"{variant}__seed{seed:04d}") for seed in seeds]
        for variant in VARIANTS
    }


def study_seeds(out: Path) -> list[int]:
    """The seeds of the study in ``out`` that every variant has a finished run of, in order."""
    found: dict[str, set[int]] = {variant: set() for variant in VARIANTS}
    for summary in (out / "runs").glob("*__seed*/summary.json"):
        variant, _, seed = summary.parent.name.rpartition("__seed")
        if variant in found and seed.isdigit():
            found[variant].add(int(seed))
    return sorted(set.intersection(*found.values()))


def plot_study(folder: Path) -> dict[str, Figure]:
    """The report's figures of the study in ``folder`` (``masnet-mj plot`` of it).

    Raises:
        FolderError: If no seed has a finished run of every variant.
    """
    seeds = study_seeds(folder)
    if not seeds:
        # Also what a sweep folder without its runs.csv (killed outright) gets: its runs/
        # holds <run_id>__seed<NNNN> folders too.
        raise FolderError(
            f"{folder}: not a reproduction with a finished run of every variant "
            f"({', '.join(VARIANTS)}) for some seed"
        )
    runs = study_runs(folder, seeds)
    return study_figures(runs, judge(runs))


def seeds_text(seeds: Sequence[int]) -> str:
    """``20 seeds (0 to 19)``, or ``3 seeds (0, 3, 5)`` when they are not consecutive."""
    seeds = list(seeds)
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{len(seeds)} seeds ({seeds[0]} to {seeds[-1]})"
    return f"{len(seeds)} seeds ({', '.join(map(str, seeds))})"


def report_text(claims: list[Claim], seeds: Sequence[int], duration: float | None) -> str:
    """The markdown of the report."""
    length = "the scenarios' own durations" if duration is None else f"{duration:g} s each"
    variants = "; ".join(
        f"`{name}` = {scenario}" + "".join(f" `--set {o}`" for o in overrides)
        for name, (scenario, overrides) in VARIANTS.items()
    )
    lines = [
        "# Reproduction of the paper's claims",
        "",
        f"Generated by `masnet-mj reproduce`: {seeds_text(seeds)} of each variant, "
        f"{length}. Medians with [first, third quartiles] over seeds. The verdict is computed: "
        "a seed meets a claim when it meets every part of its criterion (a claim passes only "
        "on what it says); at least 90 % of the seeds -> reproduced; at least 50 % -> partly; "
        "otherwise not reproduced. The parts' own fractions are given beside, in brackets. "
        "Definitions: docs/metrics.md.",
        "",
        f"Variants: {variants}.",
        "",
        "| claim | the paper | measured | criterion (per seed) | seeds meeting it | verdict |",
        "|---|---|---|---|---|---|",
    ]
    for claim in claims:
        met = f"{claim.met:.0%}"
        if len(claim.fractions) > 1:  # each part's share, beside the whole's
            parts = ", ".join(f"{chr(97 + k)} {f:.0%}" for k, f in enumerate(claim.fractions))
            met += f" ({parts})"
        lines.append(
            f"| {claim.key} | {claim.statement} | {claim.measured} | {claim.criterion} | "
            f"{met} | **{claim.verdict}** |"
        )
    lines += ["", "## Figures", ""]
    for claim in claims:
        for stem in CLAIM_FIGURES[claim.key]:
            lines += [f"{claim.key}: ![{stem}](figures/{stem}.png)", ""]
    lines.append(
        f"The run-level figures show seed {seeds[0]}; `masnet-mj plot runs/<variant>__seed<NNNN>`"
        " draws any other run."
    )
    return "\n".join(lines) + "\n"


def write_report(out: Path, seeds: int | Sequence[int], duration: float | None) -> list[Claim]:
    """Judge the claims on the runs under ``out/runs``, write ``out/report.md`` and figures.

    Args:
        out: The study's folder.
        seeds: The seeds (a list, or N for 0 .. N - 1).
        duration: The runs' duration [s], or None for the scenarios' own (for the text).
    """
    chosen = list(range(seeds)) if isinstance(seeds, int) else list(seeds)
    runs = study_runs(out, chosen)
    claims = judge(runs)
    write_figures(runs, claims, out)
    (out / "report.md").write_text(report_text(claims, chosen, duration))
    return claims


__all__ = [
    "CLAIM_FIGURES",
    "CRITERIA",
    "claim_figure",
    "plot_study",
    "report_text",
    "seeds_text",
    "study_figures",
    "study_runs",
    "study_seeds",
    "write_figures",
    "write_report",
]
