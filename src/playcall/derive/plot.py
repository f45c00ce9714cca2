"""The picture of a derivation (``playcall derive --plot FILE``): the map, each region
shaded by its fuel threshold (a share of the tank), and the worst route home from each
region as its argument measured it (docs/derive.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from playcall.derive.model import FuelThresholds
from playcall.playbook.model import Playbook
from playcall.sim.continuous import RegionMap
from playcall.sim.plots import Formats, _new_figure, _save

__all__ = ["plot_thresholds"]


def _rings(geometry: Any) -> list[Any]:
    parts = list(geometry.geoms) if hasattr(geometry, "geoms") else [geometry]
    return [p for p in parts if not p.is_empty and hasattr(p, "exterior")]


def plot_thresholds(
    playbook: Playbook,
    result: FuelThresholds,
    path: str | Path,
    *,
    formats: Formats = ("png",),
) -> tuple[Path, ...]:
    """Draw ``result`` on ``playbook``'s map; return the files written."""
    from matplotlib import colormaps
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    regions = RegionMap.from_playbook(playbook)
    minx, miny, maxx, maxy = (
        min(a.bounds[0] for a in regions.areas.values()),
        min(a.bounds[1] for a in regions.areas.values()),
        max(a.bounds[2] for a in regions.areas.values()),
        max(a.bounds[3] for a in regions.areas.values()),
    )
    width = 8.0
    height = max(3.0, width * (maxy - miny) / max(maxx - minx, 1e-9) + 0.8)
    fig = _new_figure(width, height)
    ax = fig.add_subplot()
    cmap = colormaps["YlOrRd"]
    top = max((a.share for a in result.arguments), default=1.0) or 1.0
    shares = {a.region: a.share for a in result.arguments}
    for name, area in regions.areas.items():
        share = shares.get(name)
        color = cmap(0.15 + 0.75 * share / top) if share is not None else "#dddddd"
        for polygon in _rings(area):
            vertices: list[tuple[float, float]] = []
            codes: list[int] = []
            for ring in (polygon.exterior, *polygon.interiors):
                coords = [(float(x), float(y)) for x, y in ring.coords]
                vertices += coords
                codes += [int(MplPath.MOVETO)] + [int(MplPath.LINETO)] * (len(coords) - 2)
                codes.append(int(MplPath.CLOSEPOLY))
            ax.add_patch(
                PathPatch(
                    MplPath(vertices, codes),
                    facecolor=color,
                    edgecolor="#555555",
                    linewidth=0.8,
                    alpha=0.55 if name == playbook.hub else 0.85,
                    zorder=0 if name == playbook.hub else 1,
                )
            )
    styles = ["-", "--", "-.", ":"]
    for index, argument in enumerate(a for a in result.arguments if a.legs):
        xs: list[float] = []
        ys: list[float] = []
        for leg in argument.legs:  # as the router flies it: around holes, by bend points
            points = [leg.start, *regions.path_within(leg.region, leg.start, leg.end)]
            xs += [x for x, _ in points]
            ys += [y for _, y in points]
        ax.plot(
            xs,
            ys,
            styles[index % len(styles)],
            color="#1f3b73",
            linewidth=1.4,
            zorder=3,
            label=f"worst route from {argument.region}: {argument.length:.1f} long",
        )
        ax.plot([xs[0]], [ys[0]], "o", color="#1f3b73", markersize=4, zorder=4)
        ax.annotate(
            "",
            xy=(xs[-1], ys[-1]),
            xytext=(xs[-2], ys[-2]),
            arrowprops={"arrowstyle": "->", "color": "#1f3b73", "lw": 1.4},
            zorder=4,
        )
    for name in regions.areas:
        x, y = regions.interior(name)
        if name == playbook.hub:
            x, y = minx + 0.03 * (maxx - minx), maxy - 0.05 * (maxy - miny)
        label = name
        if name in shares:
            argument = result.argument(name)
            label += f"\n{argument.threshold:.2f} ({100 * argument.share:.1f}%)"
        if name == result.charging_region:
            label += "\ncharging"
        ax.text(
            x,
            y,
            label,
            ha="left" if name == playbook.hub else "center",
            va="top" if name == playbook.hub else "center",
            fontsize=8,
            zorder=5,
        )
    ax.set_xlim(minx, maxx)
    ax.set_ylim(miny, maxy)
    ax.set_aspect("equal")
    ax.set_title(
        f"{result.playbook}: {result.sensor} thresholds by region (fuel, % of the tank)",
        fontsize=10,
    )
    ax.legend(loc="lower right", fontsize=7, framealpha=0.9)
    return _save(fig, path, formats)
