"""The picture of an evaluation (``playcall evaluate --plot FILE``): four metrics against
the mission sensors' false-positive rate, one line per variant (with and without
``confirm:``), each point with its 95 % interval (docs/evaluate.md)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from playcall.sim.plots import Formats, _new_figure, _save

PANELS: tuple[tuple[str, str], ...] = (
    ("false_alarms", "false alarms (wrong switches to behavior 2) per run"),
    ("first_correct", "time to first correct behavior (s)"),
    ("wrong_time", "wrong-behavior time per run (s)"),
    ("success", "mission success (share of runs)"),
)

_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#8e44ad")


def plot_sweep(
    sweep: Sequence[dict[str, Any]],
    labels: Sequence[str],
    title: str,
    path: str | Path,
    *,
    formats: Formats = ("png",),
) -> tuple[Path, ...]:
    """Draw the ``sweep`` rows (``{"rate", "variant", "summary"}``, the JSON document's)
    for the variants ``labels``; return the files written."""
    fig = _new_figure(9.0, 6.4)
    axes = fig.subplots(2, 2)
    for (key, name), ax in zip(PANELS, axes.flat, strict=True):
        for index, label in enumerate(labels):
            rows = [
                r
                for r in sweep
                if r["variant"] == label and r["summary"][key]["mean"] is not None
            ]
            xs = [100 * r["rate"] for r in rows]
            means = [r["summary"][key]["mean"] for r in rows]
            low = [m - r["summary"][key]["low"] for m, r in zip(means, rows, strict=True)]
            high = [r["summary"][key]["high"] - m for m, r in zip(means, rows, strict=True)]
            ax.errorbar(
                xs,
                means,
                yerr=[low, high],
                label=label,
                color=_COLOURS[index % len(_COLOURS)],
                marker="o",
                markersize=4,
                capsize=3,
                linewidth=1.5,
            )
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("false-positive rate of the mission sensor (% of samples)", fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8)
        if key == "success":
            ax.set_ylim(-0.05, 1.05)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    return _save(fig, path, formats)


__all__ = ["plot_sweep"]
