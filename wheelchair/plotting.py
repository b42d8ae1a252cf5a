"""Time-history figures in the style of the paper's Figs 6-7 and 12-14 (matplotlib, PNG)."""
from __future__ import annotations

from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)

if TYPE_CHECKING:
    from .simulate import SimulationResult

PANELS = (
    ("zdd", "sprung-mass acceleration (m/s²)"),
    ("F_zf", "front tyre load F_zf (N)"),
    ("F_zr", "rear tyre load F_zr (N)"),
    ("spring_deformation", "spring deformation (m)"),
    ("gamma", "arm angle γ (rad)"),
    ("U_f", "road / actuator input (m)"),
)


def plot_histories(results: dict[str, SimulationResult], path: str, title: str = "") -> None:
    """Draw each labelled result's histories in six panels and save a PNG to `path`."""
    fig, axes = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    for label, result in results.items():
        h = result.histories_
        for ax, (key, ylabel) in zip(axes.flat, PANELS):
            ax.plot(h["t"], h[key], lw=1.0, label=label)
            if key == "U_f":
                ax.plot(h["t"], h["U_r"], lw=1.0, ls="--", label=f"{label} (rear)")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes.flat[0].legend(loc="best", fontsize=8)
    axes.flat[-1].legend(loc="best", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
