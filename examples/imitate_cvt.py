"""Imitate Algorithm 1, then evaluate the learned policy against CVT and consensus.

    python examples/imitate_cvt.py                 # the study of docs/learning.md, ~10 min
    python examples/imitate_cvt.py --quick         # a small budget (CI): ~1 min

1. Collect (observation -> CVT step) pairs: the gymnasium environment driven by CVT's own
   targets (each robot's centroid), on the training seeds of ``paper-static-cvt``.
2. Fit the linear model of ``learned_cvt.py`` by least squares; save its weights.
3. Evaluate ``learned_cvt:LearnedCVT``, ``cvt`` and ``consensus`` with ``masnet_mj.sweep``
   on other seeds of the paper's scenario, and on ``swarm-100`` (100 robots, 10^5 sensors),
   which the model never saw; print the medians and write ``learned_cvt.png``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # learned_cvt, for this process and the sweep's workers

import learned_cvt  # noqa: E402

import masnet_mj  # noqa: E402
from masnet_mj.envs import CoverageEnv  # noqa: E402

POLICIES = ("cvt", "consensus", "learned_cvt:LearnedCVT")


def collect(seeds: list[int], duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Features and CVT steps of every robot at every tick of the training episodes."""
    inputs, steps = [], []
    for seed in seeds:
        env = CoverageEnv(
            "paper-static-cvt",
            duration=duration,
            neighbours=learned_cvt.NEIGHBOURS,
            map_cells=learned_cvt.MAP_CELLS,
        )
        observation, _ = env.reset(seed=seed)
        done = False
        while not done:
            state = env.core.state
            assert state is not None
            inputs.append(learned_cvt.features(observation))
            steps.append(state.partition.centroids - state.positions)
            observation, _, terminated, truncated, _ = env.step(state.partition.centroids)
            done = terminated or truncated
    return np.vstack(inputs), np.vstack(steps)


def fit(inputs: np.ndarray, steps: np.ndarray, ridge: float = 1e-6) -> np.ndarray:
    """Least squares with a small ridge (features that never vary stay finite). Shape (f, 2)."""
    gram = inputs.T @ inputs + ridge * np.eye(inputs.shape[1])
    return np.linalg.solve(gram, inputs.T @ steps)


def evaluate(scenario: str, seeds: str, duration: float, out: Path) -> dict[str, dict]:
    table = {}
    for policy in POLICIES:
        name = policy.split(":")[0]
        rows = masnet_mj.sweep(
            [scenario],
            seeds=seeds,
            out=out / f"{scenario}-{name}",
            overrides=[f"policy.algorithm={policy}"],
            duration=duration,
        )
        table[name] = {
            "h1_final": statistics.median(r["h1_final"] for r in rows),
            "h2_tail_mean": statistics.median(r["h2_tail_mean"] for r in rows),
            "runs": len(rows),
        }
    return table


def figure(tables: dict[str, dict[str, dict]], path: Path) -> None:
    """H1 and H2 of each policy over CVT's, per scenario (the two scenarios' own scales differ
    by orders of magnitude: a ratio puts them on one axis)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    names = list(next(iter(tables.values())))
    width = 0.8 / len(tables)
    for ax, key, label in (
        (axes[0], "h1_final", "H1 final / CVT's"),
        (axes[1], "h2_tail_mean", "H2 (mean of the last 10 %) / CVT's"),
    ):
        for i, (scenario, table) in enumerate(tables.items()):
            ratios = [table[n][key] / table["cvt"][key] for n in names]
            ax.bar(np.arange(len(names)) + i * width, ratios, width, label=scenario)
        ax.axhline(1.0, color="0.3", linewidth=0.8)
        ax.set_yscale("log")  # the ratios span decades
        ax.set_xticks(np.arange(len(names)) + width * (len(tables) - 1) / 2, names)
        ax.set_title(label, fontsize=10)
    axes[0].set_ylabel("ratio to Algorithm 1 (CVT)")
    axes[1].legend(fontsize=8, loc="upper left")
    fig.suptitle("Learned CVT against Algorithms 1 and 2 (medians over seeds)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a small budget")
    parser.add_argument("--out", type=Path, default=Path("out/imitate_cvt"))
    args = parser.parse_args()
    train = [100, 101] if args.quick else [100, 101, 102, 103, 104, 105]
    inputs, steps = collect(train, duration=4.0 if args.quick else 20.0)
    weights = fit(inputs, steps)
    residual = np.sqrt(np.mean(np.sum((inputs @ weights - steps) ** 2, axis=1)))
    baseline = np.sqrt(np.mean(np.sum(steps**2, axis=1)))
    np.savez(learned_cvt.WEIGHTS, weights=weights)
    print(f"fitted on {len(inputs)} pairs: rms error {residual:.4f} m (steps rms {baseline:.4f} m)")
    quick = args.quick
    tables = {
        "paper-static-cvt": evaluate(
            "paper-static-cvt", "0-1" if quick else "0-9", 5.0 if quick else 40.0, args.out
        ),
        "swarm-100": evaluate(
            "swarm-100", "0" if quick else "0-2", 1.0 if quick else 20.0, args.out
        ),
    }
    for scenario, table in tables.items():
        for name, row in table.items():
            h1, h2 = row["h1_final"], row["h2_tail_mean"]
            print(f"{scenario:18s} {name:12s} H1 {h1:.4g}  H2 tail {h2:.3e}")
    figure(tables, args.out / "learned_cvt.png")
    print(f"wrote {args.out / 'learned_cvt.png'}")


if __name__ == "__main__":
    main()
