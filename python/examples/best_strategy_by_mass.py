"""Which contact strategy moves a box fastest, by the box's mass?

A worked example of the sparky package: for each mass, the best feasible
acceleration of each strategy over a grid of postures (theta, phi), as
`sparky-dyn push-pull --vary M=...` computes it, and a plot of the three.

    python examples/best_strategy_by_mass.py [OUT.png]
"""

from __future__ import annotations

import sys

import numpy as np

import sparky


def best_gains(masses: np.ndarray, theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Best gain (m/s^2, NaN where infeasible) of each strategy at each mass."""
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    out = np.full((masses.size, len(sparky.STRATEGIES)), np.nan)
    for i, mass in enumerate(masses):
        c = sparky.push_pull(th, ph, params=sparky.Params(M=float(mass)), on_invalid="nan")
        for j, s in enumerate(sparky.STRATEGIES):
            feasible = c[f"feasible_{s}"]
            if feasible.any():
                out[i, j] = np.max(c[f"gain_{s}"][feasible])
    return out


def main() -> None:
    masses = np.linspace(5, 100, 96)
    gains = best_gains(masses, np.linspace(0.1, 1.5, 57), np.linspace(-0.6, 0.6, 49))
    winner = np.where(np.nanmax(gains, axis=1) > 0, np.nanargmax(np.nan_to_num(gains, nan=-np.inf),
                                                                 axis=1), -1)
    for name, j in zip(sparky.STRATEGIES, range(3)):
        won = masses[winner == j]
        print(f"{name}: wins at {won.size} masses" + (f", {won.min():g} to {won.max():g} kg"
                                                       if won.size else ""))
    print(f"none accelerates the box from {masses[winner == -1].min():g} kg"
          if (winner == -1).any() else "some strategy accelerates the box at every mass")
    if len(sys.argv) > 1:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4))
        for j, name in enumerate(sparky.STRATEGIES):
            ax.plot(masses, gains[:, j], label=name)
        ax.axhline(0, color="grey", lw=0.5)
        ax.set(xlabel="box mass M [kg]", ylabel="best feasible acceleration [m/s^2]",
               title="Sparky: the best strategy by mass")
        ax.legend()
        fig.savefig(sys.argv[1], dpi=100)


if __name__ == "__main__":
    main()
