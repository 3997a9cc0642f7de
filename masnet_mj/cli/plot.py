"""``masnet-mj plot``: figures of run and sweep folders (matplotlib, headless)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from masnet_mj.exceptions import OutputError


def add_parser(sub: Any) -> None:
    """The ``plot`` subcommand and its options."""
    plot = sub.add_parser("plot", help="figures of run, sweep or reproduction folders")
    plot.add_argument("folders", nargs="+", type=Path, metavar="RUN_OR_SWEEP_DIR")
    plot.add_argument(
        "--out",
        type=Path,
        help="folder for the figures (default: DIR/figures for one folder, ./figures for several)",
    )
    plot.add_argument(
        "--format", default="png", help="comma-separated formats: png, svg, pdf (default png)"
    )


def formats(given: str) -> list[str]:
    """The ``--format`` list, checked.

    Raises:
        OutputError: ``--format: unknown format 'X'. Available: png, svg, pdf``.
    """
    from masnet_mj.plots.style import FORMATS

    chosen = [f.strip().lower() for f in given.split(",") if f.strip()]
    for fmt in chosen or [""]:
        if fmt not in FORMATS:
            raise OutputError(f"--format: unknown format {fmt!r}. Available: {', '.join(FORMATS)}")
    return chosen


def main(args: argparse.Namespace) -> int:
    """Run the command; returns the exit status."""
    from masnet_mj.output import probe_folder
    from masnet_mj.plots import folder_kind, plot_folders
    from masnet_mj.reproduce.report import plot_study

    chosen = formats(args.format)
    for folder in args.folders:
        folder_kind(folder)
    out = default_out(args.folders) if args.out is None else args.out
    probe_folder(out, "--out")
    written = plot_folders(args.folders, out, chosen, study_figures=plot_study)
    print(f"wrote {len(written)} figures to {out}")
    return 0


def default_out(folders: list[Path]) -> Path:
    """Where the figures go without ``--out``: beside one folder's data (``DIR/figures``, as
    ``reproduce`` writes its own), or ``figures`` in the working folder for several."""
    return folders[0] / "figures" if len(folders) == 1 else Path("figures")
