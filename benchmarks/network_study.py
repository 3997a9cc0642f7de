"""The network study of docs/network.md (issue 26): how CVT, consensus and settled consensus
degrade as the network loses, delays and limits what reaches the robots.

    python benchmarks/network_study.py --out out/network            # the study (~1 h, 2 cores)
    python benchmarks/network_study.py --out out/network --table    # the table again, no runs

Three sweeps, one factor each, with the package's own commands: ``masnet-mj sweep
paper-static-consensus settled-consensus --baseline paper-static-cvt`` over ``network.loss``
and ``network.delay``, and without the baseline over ``network.robot_range`` (with
``network.eternal_in_range = true``: every link within the radius), then ``masnet-mj plot``
on each sweep folder (``against_*.png``, medians and quartiles against the factor). Sweeps
resume: a stopped study picks up where it was. Prints the Markdown table of docs/network.md
from the sweeps' ``aggregate.csv`` and ``paired_aggregate.csv`` (means over seeds with their
95 % bootstrap intervals).
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ("paper-static-consensus", "settled-consensus")
BASELINE = "paper-static-cvt"
#: Factor -> (grid values, further one-valued --grid items, whether CVT runs too; a --grid
#: rather than a --set since a sweep checks its --set items on the scenario alone, where
#: ``network.eternal_in_range`` has no range to limit yet). The perfect network is
#: the loss sweep's 0; CVT's robots send no messages, so the robot range leaves CVT as it is
#: (its runs there would be the perfect network's, to rounding: not run again).
FACTORS: dict[str, tuple[str, tuple[str, ...], bool]] = {
    "network.loss": ("0.0,0.1,0.3,0.5,0.8", (), True),
    "network.delay": ("0.1,0.5,1.0", (), True),
    "network.robot_range": ("0.15,0.3,0.5", ("network.eternal_in_range=true",), False),
}
LABELS = {
    "paper-static-cvt": "cvt",
    "paper-static-consensus": "consensus",
    "settled-consensus": "settled",
}


def run(out: Path, seeds: str, duration: float, jobs: int) -> None:
    """The three sweeps and their figures."""
    for key, (values, sets, with_cvt) in FACTORS.items():
        folder = out / key.split(".")[1]
        command = [sys.executable, "-m", "masnet_mj", "sweep", *SCENARIOS]
        if with_cvt:
            command += ["--baseline", BASELINE]
        command += ["--seeds", seeds, "--grid", f"{key}={values}"]
        command += ["--duration", str(duration), "--jobs", str(jobs), "--out", str(folder)]
        for item in sets:
            command += ["--grid", item]
        print(" ".join(command[2:]), file=sys.stderr)
        subprocess.run(command, check=False, cwd=ROOT)
        plot = [sys.executable, "-m", "masnet_mj", "plot", str(folder), "--out"]
        subprocess.run([*plot, str(folder / "figures")], check=True, cwd=ROOT)


def _read(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def _cell(row: dict[str, str] | None, digits: int = 2) -> str:
    if row is None or not row["mean"]:
        return ""
    mean, low, high = (float(row[k]) for k in ("mean", "ci_low", "ci_high"))
    return f"{mean:.{digits}e} [{low:.{digits}e}, {high:.{digits}e}]"


def _at(row: dict[str, str], point: dict[str, str]) -> bool:
    return all(row.get(k) == v for k, v in point.items())


def _find(rows: list[dict[str, str]], point: dict[str, str], figure: str) -> dict[str, str] | None:
    """The row of one scenario, grid point and figure of an aggregate table."""
    return next((r for r in rows if _at(r, point) and r.get("metric") == figure), None)


def table(out: Path) -> str:
    """The Markdown table: per factor value, H2 and H1 tail means and contacts per algorithm,
    and consensus's H2 over CVT's (paired by seed)."""
    lines = [
        "| factor | value | algorithm | H2 tail mean [95 % CI] | H1 tail mean [95 % CI] | "
        "contacts (max) | H2 / CVT's H2 [95 % CI] |",
        "|---|---|---|---|---|---|---|",
    ]
    for key in FACTORS:
        folder = out / key.split(".")[1]
        aggregate = _read(folder / "aggregate.csv")
        with_cvt = FACTORS[key][2]
        paired = _read(folder / "paired_aggregate.csv") if with_cvt else []
        runs = _read(folder / "runs.csv")
        values = list(dict.fromkeys(row[key] for row in aggregate))
        for value in values:
            for scenario in (BASELINE, *SCENARIOS) if with_cvt else SCENARIOS:
                point = {"scenario": scenario, key: value}
                contacts = [
                    int(float(r["robot_contacts"]))
                    for r in runs
                    if _at(r, point) and r["robot_contacts"]
                ]
                ratio = "" if scenario == BASELINE else _cell(_find(paired, point, "h2_tail_mean"))
                lines.append(
                    f"| {key.split('.')[1]} | {value} | {LABELS[scenario]} | "
                    f"{_cell(_find(aggregate, point, 'h2_tail_mean'))} | "
                    f"{_cell(_find(aggregate, point, 'h1_tail_mean'))} | "
                    f"{max(contacts, default=0)} | {ratio} |"
                )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "network")
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--duration", type=float, default=20.0, help="[s] per run")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--table", action="store_true", help="only print the table")
    args = parser.parse_args()
    if not args.table:
        run(args.out, args.seeds, args.duration, args.jobs)
    print(table(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
