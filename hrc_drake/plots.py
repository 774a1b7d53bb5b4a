"""The two plots of the paper's Fig. 9, from a run log, as PNG files.

Top plot: speed scaling (blue) and minimum distance (green) over time;
bottom plot: the robot's TCP speed (red). Drawn on bare matplotlib Figures
(no pyplot), so no display is needed and a notebook's backend is left alone.
"""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure


def paper_threshold(scenario) -> float | None:
    """The hysteresis threshold to draw on the minimum distance: the paper's rows release at
    it; the certified law's hysteresis is a delayed restart certificate instead (None)."""
    safety = scenario.safety
    return safety.hysteresis_threshold if safety.rows == "paper" else None


def plot_scaling_distance(log: dict, path: Path, hysteresis_threshold: float | None = None) -> Path:
    """Speed scaling (commanded and applied) and minimum distance over time."""
    figure = Figure(figsize=(9, 3.8), dpi=110)
    scaling_axis = figure.subplots()
    time = log["time"]
    scaling_axis.plot(time, log["delta_commanded"], color="tab:blue", label="delta (commanded)")
    scaling_axis.plot(
        time,
        log["delta_applied"],
        color="tab:blue",
        alpha=0.45,
        linestyle="--",
        label="delta (applied by the controller)",
    )
    scaling_axis.set_ylim(-0.05, 1.1)
    scaling_axis.set_xlabel("time (s)")
    scaling_axis.set_ylabel("speed scaling delta", color="tab:blue")
    distance_axis = scaling_axis.twinx()
    distance = np.where(np.isfinite(log["min_distance"]), log["min_distance"], np.nan)
    distance_axis.plot(time, distance, color="tab:green", label="minimum distance")
    if hysteresis_threshold is not None:
        distance_axis.axhline(
            hysteresis_threshold,
            color="tab:green",
            linestyle=":",
            linewidth=1,
            label="hysteresis threshold",
        )
    distance_axis.set_ylabel("minimum distance (m)", color="tab:green")
    distance_axis.set_ylim(bottom=0.0)
    lines = scaling_axis.get_legend_handles_labels()
    more = distance_axis.get_legend_handles_labels()
    scaling_axis.legend(lines[0] + more[0], lines[1] + more[1], loc="lower left", fontsize=8)
    scaling_axis.set_title("Speed scaling and minimum distance (cf. Fig. 9, top)")
    scaling_axis.grid(alpha=0.3)
    return _save(figure, path)


def plot_tcp_speed(log: dict, path: Path) -> Path:
    """The robot's TCP speed over time."""
    figure = Figure(figsize=(9, 3.0), dpi=110)
    axis = figure.subplots()
    axis.plot(log["time"], log["tcp_speed"], color="tab:red")
    axis.set_xlabel("time (s)")
    axis.set_ylabel("TCP speed (m/s)")
    axis.set_ylim(bottom=0.0)
    axis.set_title("Robot TCP speed (cf. Fig. 9, bottom)")
    axis.grid(alpha=0.3)
    return _save(figure, path)


def _save(figure, path: Path) -> Path:
    path = Path(path)
    figure.tight_layout()
    figure.savefig(path)
    return path
