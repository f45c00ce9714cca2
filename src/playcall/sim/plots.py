"""Pictures of a run: the timeline of propositions (the paper's Figures 2-5) and the map.

Both functions draw with matplotlib's object API (:class:`~matplotlib.figure.Figure` on an
Agg canvas, no pyplot and no global backend), write one file per requested format and
return the paths written. Every file is written to a temporary file in the target
directory first and moved into place with :func:`os.replace`, so a reader never sees a
half-written picture.

* :func:`plot_timeline` draws one on/off lane per play (command), mission sensor, health
  sensor, behavior and region, in the order of :class:`~playcall.sim.trace.Lanes`, grouped
  and coloured by kind, with a filled bar wherever the proposition is true and the
  executor's events (``assumption-violation``, ``fallback``, ...) as red markers on top.
* :func:`plot_map` draws the regions from their polygons (or, for regions without one, an
  automatic layout on a circle around the hub), the hub as the background area, and the
  vehicle's path through the regions it visits, with arrows, step numbers and the start.

Why one module of this size: the timeline and the map share matplotlib's figure set-up
and the styling of plays, behaviors and sensors.
"""

from __future__ import annotations

import itertools
import math
import textwrap
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.patches import FancyArrowPatch
from matplotlib.patches import Polygon as PolygonPatch
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry import box
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from playcall.files import atomic_file
from playcall.playbook.model import Playbook, Region
from playcall.sim.trace import Trace, TraceStep

__all__ = ["plot_map", "plot_timeline"]

Formats = Sequence[str]

# Colour per lane group (fill of the "true" bars, tint of the group band, label colour).
_GROUP_COLOURS: dict[str, str] = {
    "plays": "#1f77b4",
    "mission sensors": "#2ca02c",
    "health sensors": "#d68910",
    "behaviors": "#8e44ad",
    "regions": "#17857a",
}
_EVENT_COLOUR = "#d62728"
_EVENT_MARKERS = ("v", "X", "D", "P", "*", "s", "^", "o")

# Region fills for the map (hub excluded), cycled.
_REGION_COLOURS = (
    "#4c9be8",
    "#f0a43a",
    "#5cb85c",
    "#c77dd1",
    "#e8684a",
    "#46b5b0",
    "#b8a13a",
    "#8c8cd9",
    "#d97aa5",
    "#7f9c6b",
)
_HUB_FILL = "#eef1f4"
_HUB_EDGE = "#9aa5b1"
_PATH_COLOUR = "#222222"

# rcParams for every save: SVG text stays text (searchable, testable), output is
# reproducible (fixed hash salt, no date).
_RC: dict[Any, Any] = {
    "svg.fonttype": "none",
    "svg.hashsalt": "playcall",
}


# --- output ------------------------------------------------------------------------


def _targets(path: str | Path, formats: Formats) -> list[tuple[str, Path]]:
    supported = FigureCanvasAgg.get_supported_filetypes()
    if isinstance(formats, str):
        formats = (formats,)
    if not formats:
        raise ValueError("no output format given")
    base = Path(path)
    if base.suffix.lower().lstrip(".") in supported:
        base = base.with_suffix("")
    out: list[tuple[str, Path]] = []
    for fmt in formats:
        f = fmt.lower().lstrip(".")
        if f not in supported:
            raise ValueError(
                f"unsupported picture format {fmt!r} (one of {', '.join(sorted(supported))})"
            )
        target = base.with_name(f"{base.name}.{f}")
        if all(t != target for _, t in out):
            out.append((f, target))
    return out


def _save(fig: Figure, path: str | Path, formats: Formats) -> tuple[Path, ...]:
    """Write ``fig`` once per format, each atomically; return the paths written."""
    targets = _targets(path, formats)
    FigureCanvasAgg(fig)
    written: list[Path] = []
    for fmt, target in targets:
        with atomic_file(target) as fh:
            metadata: dict[str, Any] | None = None
            if fmt in ("svg", "pdf"):
                metadata = {"Date": None}
            with matplotlib.rc_context(_RC):
                fig.savefig(fh, format=fmt, dpi=150, metadata=metadata)
        written.append(target)
    return tuple(written)


def _new_figure(width: float, height: float) -> Figure:
    with matplotlib.rc_context(_RC):
        fig = Figure(
            figsize=(width, height),
            layout=ConstrainedLayoutEngine(h_pad=0.12, w_pad=0.12),
        )
    return fig


# --- timeline ----------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class _Lane:
    group: str
    name: str
    on: Callable[[TraceStep], bool]


def _lanes(trace: Trace) -> list[_Lane]:
    lanes = trace.lanes
    out: list[_Lane] = []

    def play(n: str) -> Callable[[TraceStep], bool]:
        return lambda s: s.play == n

    def sensor(n: str) -> Callable[[TraceStep], bool]:
        return lambda s: bool(dict(s.sensors).get(n, False))

    def behavior(n: str) -> Callable[[TraceStep], bool]:
        return lambda s: n in s.behaviors

    def region(n: str) -> Callable[[TraceStep], bool]:
        return lambda s: s.region == n

    out += [_Lane("plays", n, play(n)) for n in lanes.plays]
    out += [_Lane("mission sensors", n, sensor(n)) for n in lanes.mission_sensors]
    out += [_Lane("health sensors", n, sensor(n)) for n in lanes.health_sensors]
    out += [_Lane("behaviors", n, behavior(n)) for n in lanes.behaviors]
    out += [_Lane("regions", n, region(n)) for n in lanes.regions]
    return out


def _runs(xs: Iterable[int]) -> list[tuple[int, int]]:
    """Runs of consecutive integers as (start, length)."""
    runs: list[tuple[int, int]] = []
    for x in xs:
        if runs and runs[-1][0] + runs[-1][1] == x:
            runs[-1] = (runs[-1][0], runs[-1][1] + 1)
        else:
            runs.append((x, 1))
    return runs


def _tick_every(n: int) -> int:
    for every in (1, 2, 5, 10, 20, 50, 100):
        if n / every <= 40:
            return every
    return max(1, n // 40)


def plot_timeline(
    trace: Trace, path: str | Path, *, formats: Formats = ("png", "svg")
) -> tuple[Path, ...]:
    """Draw ``trace`` as on/off lanes over its steps; write ``path`` once per format.

    ``path`` is given without a suffix (a known picture suffix is stripped); the files
    written are ``path.<format>`` for each format, returned in that order.
    """
    lanes = _lanes(trace)
    steps = trace.steps
    xs = [s.step for s in steps]
    first = min(xs) if xs else 0
    last = max(xs) if xs else 0
    n = last - first + 1

    # y layout: lanes top to bottom, a header gap above each group.
    lane_h, gap = 1.0, 0.9
    y = 0.0
    rows: list[tuple[_Lane, float]] = []
    headers: list[tuple[str, float, float]] = []  # group, y of header, y of group bottom
    for i, lane in enumerate(lanes):
        if i == 0 or lanes[i - 1].group != lane.group:
            y += gap
            headers.append((lane.group, y - gap / 2, y))
        rows.append((lane, y + lane_h / 2))
        y += lane_h
    total = y

    events: dict[str, list[int]] = {}
    for s in steps:
        for e in s.events:
            events.setdefault(e, []).append(s.step)
    event_band = 1.2 if events else 0.0

    width = min(18.0, max(8.0, 3.0 + 0.24 * n))
    height = 1.3 + 0.27 * (total + event_band) + (0.35 if events else 0.0)
    fig = _new_figure(width, height)
    ax = fig.add_subplot()

    left, right = first - 0.5, last + 0.5
    # Group bands, header labels, lanes.
    group_bounds: dict[str, list[float]] = {}
    for lane, yc in rows:
        b = group_bounds.setdefault(lane.group, [yc - lane_h / 2, yc + lane_h / 2])
        b[1] = yc + lane_h / 2
    for group, yh, _ in headers:
        colour = _GROUP_COLOURS[group]
        lo, hi = group_bounds[group]
        ax.axhspan(lo, hi, color=colour, alpha=0.06, lw=0, zorder=0)
        ax.text(
            left,
            yh,
            f" {group}",
            color=colour,
            fontsize=8.5,
            fontweight="bold",
            va="center",
            ha="left",
            zorder=4,
        )
    for lane, yc in rows:
        colour = _GROUP_COLOURS[lane.group]
        ax.axhline(yc + lane_h / 2, color="#d9d9d9", lw=0.5, zorder=0.5)
        on = [s.step for s in steps if lane.on(s)]
        runs = _runs(sorted(on))
        if runs:
            ax.broken_barh(
                [(start - 0.5, length) for start, length in runs],
                (yc - 0.36 * lane_h, 0.72 * lane_h),
                facecolors=colour,
                edgecolors="white",
                linewidth=0.6,
                zorder=2,
            )

    # Events: a red marker per event kind in a band above the lanes, and a faint red
    # line down through the lanes at that step.
    if events:
        band_y = -event_band / 2
        offsets = _event_offsets(len(events))
        for k, (name, at) in enumerate(sorted(events.items())):
            marker = _EVENT_MARKERS[k % len(_EVENT_MARKERS)]
            ax.scatter(
                at,
                [band_y + offsets[k]] * len(at),
                marker=marker,
                s=46,
                color=_EVENT_COLOUR,
                edgecolors="white",
                linewidths=0.5,
                zorder=5,
                label=name,
                clip_on=False,
            )
            for x in at:
                ax.axvline(x, color=_EVENT_COLOUR, alpha=0.18, lw=1.2, zorder=1)
        ax.axhline(0, color="#bbbbbb", lw=0.6, zorder=0.5)
        fig.legend(
            loc="outside lower center",
            ncol=min(5, len(events)),
            fontsize=8,
            frameon=False,
            handletextpad=0.3,
            columnspacing=1.5,
        )

    ax.set_xlim(left, right)
    ax.set_ylim(total + 0.1, -event_band if events else 0)
    ticks = [(yc, lane.name, _GROUP_COLOURS[lane.group]) for lane, yc in rows]
    if events:
        ticks.insert(0, (-event_band / 2, "events", _EVENT_COLOUR))
    ax.set_yticks([t[0] for t in ticks], [t[1] for t in ticks], fontsize=8.5)
    for label, (_, _, colour) in zip(ax.get_yticklabels(), ticks, strict=True):
        label.set_color(colour)
    ax.tick_params(axis="y", length=0)
    every = _tick_every(n)
    major = [x for x in range(first, last + 1) if (x - first) % every == 0]
    ax.set_xticks(major, [str(x) for x in major], fontsize=8)
    if every > 1:
        ax.set_xticks(list(range(first, last + 1)), minor=True)
    ax.tick_params(axis="x", which="both", direction="out", length=3, top=False)
    ax.set_xlabel("step", fontsize=9)
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)
    ax.set_title(trace.title, fontsize=11, loc="left", fontweight="bold")
    if not lanes:
        ax.text(0.5, 0.5, "(no lanes)", transform=ax.transAxes, ha="center", color="gray")
    return _save(fig, path, formats)


def _event_offsets(k: int) -> list[float]:
    """Vertical offsets in the event band so coinciding events of different kinds show."""
    if k == 1:
        return [0.0]
    span = 0.5
    return [-span / 2 + span * i / (k - 1) for i in range(k)]


# --- map ---------------------------------------------------------------------------


def _polygon(region: Region) -> BaseGeometry | None:
    if region.polygon is None or len(region.polygon) < 3:
        return None
    poly = ShapelyPolygon(region.polygon)
    if not poly.is_valid:
        poly = poly.buffer(0)
    if poly.is_empty or poly.area <= 0:
        return None
    return poly


def _layout(playbook: Playbook, hub_as_background: bool) -> tuple[dict[str, BaseGeometry], bool]:
    """A shape for every region: its polygon, or a place on a circle around the hub.

    Returns the shapes and whether any region was laid out automatically.
    """
    hub = playbook.hub
    shapes: dict[str, BaseGeometry] = {}
    for r in playbook.regions:
        p = _polygon(r)
        if p is not None:
            shapes[r.name] = p
    missing = [r.name for r in playbook.regions if r.name not in shapes]
    if not missing:
        return shapes, False

    others = [s for name, s in shapes.items() if name != hub]
    if others:
        minx, miny, maxx, maxy = unary_union(others).bounds
        cx, cy = (minx + maxx) / 2, (miny + maxy) / 2
        extent = max(maxx - minx, maxy - miny, 1e-9)
        size = extent / 4
        radius = extent / 2 + size * 1.2
    elif hub in shapes:
        c = shapes[hub].representative_point()
        minx, miny, maxx, maxy = shapes[hub].bounds
        cx, cy = c.x, c.y
        extent = max(maxx - minx, maxy - miny, 1e-9)
        size = extent / 8
        radius = extent / 3
    else:
        cx, cy, size, radius = 0.0, 0.0, 1.0, 0.0

    ring = [n for n in missing if n != hub]
    hub_in_ring = hub in missing and not hub_as_background and (others or hub in shapes)
    if hub_in_ring:
        ring.append(hub)
    if hub in missing and not hub_as_background and not hub_in_ring:
        shapes[hub] = ShapelyPoint(cx, cy).buffer(size * 0.8)
    if ring:
        if radius == 0.0:
            # Nothing drawn yet: a ring of regular squares, far enough apart not to touch.
            radius = max(2.6, 1.1 * len(ring) / math.pi) if len(ring) > 1 else 0.0
            if not hub_as_background and hub in shapes:
                radius = max(radius, 2.8)
        for i, name in enumerate(ring):
            angle = math.pi / 2 - 2 * math.pi * i / len(ring)
            x, y = cx + radius * math.cos(angle), cy + radius * math.sin(angle)
            h = size
            shapes[name] = ShapelyPolygon(
                [
                    (x - h, y - h * 0.75),
                    (x + h, y - h * 0.75),
                    (x + h, y + h * 0.75),
                    (x - h, y + h * 0.75),
                ]
            )
    if hub in missing and hub_as_background:
        rest = [s for name, s in shapes.items() if name != hub]
        area = unary_union(rest)
        minx, miny, maxx, maxy = area.bounds
        margin = max(maxx - minx, maxy - miny, 1.0) * 0.12
        shapes[hub] = area.envelope.buffer(margin, join_style="mitre")
    return shapes, True


def _inner(shape: BaseGeometry) -> BaseGeometry:
    """``shape`` shrunk a little, so points picked in it keep off its border."""
    minx, miny, maxx, maxy = shape.bounds
    inner = shape.buffer(-0.04 * min(maxx - minx, maxy - miny))
    return inner if not inner.is_empty and inner.area > 0 else shape


def _largest(shape: BaseGeometry) -> BaseGeometry:
    parts = list(getattr(shape, "geoms", [shape]))
    polys = [g for g in parts if g.area > 0]
    return max(polys, key=lambda g: g.area) if polys else shape


def _free_hub(shapes: dict[str, BaseGeometry], hub: str) -> BaseGeometry:
    """The hub's own area: its polygon minus the other regions (the whole, if none is left)."""
    rest = [s for n, s in shapes.items() if n != hub]
    if not rest:
        return shapes[hub]
    free = shapes[hub].difference(unary_union(rest))
    return free if not free.is_empty and free.area > 0 else shapes[hub]


def _nodes(
    shapes: dict[str, BaseGeometry], hub: str, background: bool
) -> tuple[dict[str, Any], dict[str, bool]]:
    """Where the path passes in each region, and which regions have their label on top.

    The background hub: a free point well clear of the others and near the middle of
    them, so the star's legs are short. Any other region: a point inside its part facing
    the hub (or the middle of the map); its label goes in the part facing away, so the
    legs to and from the hub do not cross it.
    """
    centres = {n: _inner(s).representative_point() for n, s in shapes.items()}
    nodes: dict[str, Any] = {}
    if background and hub in shapes:
        others = [p for n, p in centres.items() if n != hub]
        ref = nodes[hub] = _hub_node(_largest(_free_hub(shapes, hub)), others)
    elif hub in shapes:
        ref = centres[hub]
    else:
        ref = unary_union(list(shapes.values())).centroid if shapes else ShapelyPoint(0, 0)
    top: dict[str, bool] = {}
    for name, shape in shapes.items():
        if name in nodes:
            continue
        minx, miny, maxx, maxy = shape.bounds
        hub_above = ref.y > (miny + maxy) / 2 + 1e-9 * (maxy - miny + 1) and name != hub
        top[name] = not hub_above
        if hub_above:
            part = box(minx, miny + 0.4 * (maxy - miny), maxx, maxy)
        else:
            part = box(minx, miny, maxx, miny + 0.6 * (maxy - miny))
        half = shape.intersection(part)
        target = _largest(half) if not half.is_empty and half.area > 0 else shape
        nodes[name] = _inner(target).representative_point()
    return nodes, top


def _hub_node(free: BaseGeometry, others: list[Any]) -> Any:
    """A point of the hub's free area well clear of the other regions and near them.

    Among grid points with at least half the best clearance, the one with the least total
    distance to the other regions' points (the middle of the star).
    """
    minx, miny, maxx, maxy = free.bounds
    n = 41
    border = free.boundary
    cands: list[tuple[float, Any]] = []
    for i in range(n):
        for j in range(n):
            p = ShapelyPoint(minx + (maxx - minx) * i / (n - 1), miny + (maxy - miny) * j / (n - 1))
            if free.contains(p):
                cands.append((border.distance(p), p))
    if not cands:
        return free.representative_point()
    best = max(d for d, _ in cands)
    if not others:
        return max(cands, key=lambda c: c[0])[1]
    ok = [p for d, p in cands if d >= 0.5 * best]
    return min(ok, key=lambda p: sum(p.distance(o) for o in others))


def _label_spot(
    name: str, shapes: dict[str, BaseGeometry], hub: str, background: bool, on_top: bool
) -> tuple[float, float, str]:
    """Where a region's label goes (x, y, horizontal alignment).

    The label hangs below the point when ``on_top`` (or for the background hub), and
    stands above it otherwise.
    """
    shape = shapes[name]
    minx, miny, maxx, maxy = shape.bounds
    if name == hub and background:
        free = _free_hub(shapes, hub)
        m = 0.03 * max(maxx - minx, maxy - miny)
        corner = ShapelyPoint(minx + m, maxy - m)
        if free.contains(corner):
            return corner.x, corner.y, "left"
        p = _largest(_inner(free)).representative_point()
        return p.x, p.y, "center"
    # The top (bottom) of the region on the vertical through a point inside it.
    p = _inner(shape).representative_point()
    line = shape.intersection(box(p.x - 1e-9 * (maxx - minx + 1), miny, p.x, maxy))
    if line.is_empty:
        return p.x, (maxy if on_top else miny), "center"
    return p.x, (line.bounds[3] if on_top else line.bounds[1]), "center"


def _draw_shape(ax: Any, shape: BaseGeometry, **style: Any) -> None:
    for part in getattr(shape, "geoms", [shape]):
        if not isinstance(part, ShapelyPolygon):
            continue
        ax.add_patch(PolygonPatch(list(part.exterior.coords), closed=True, **style))
        for hole in part.interiors:
            ax.add_patch(
                PolygonPatch(
                    list(hole.coords),
                    closed=True,
                    facecolor="white",
                    edgecolor=style.get("edgecolor", "none"),
                    lw=style.get("lw", 1.0),
                    zorder=style.get("zorder", 1),
                )
            )


def _badge_spot(
    a: tuple[float, float],
    b: tuple[float, float],
    rad: float,
    blockers: BaseGeometry,
    prefer: float = 0.5,
) -> tuple[float, float]:
    """A point on the arc3 curve from a to b for the leg's step label, off the regions.

    The curve is a quadratic Bézier with control point as matplotlib's ``arc3`` computes
    it (in display space, equal to data space up to scale with an equal aspect).
    """
    (x1, y1), (x2, y2) = a, b
    cx = (x1 + x2) / 2 + rad * (y2 - y1)
    cy = (y1 + y2) / 2 - rad * (x2 - x1)

    def at(t: float) -> tuple[float, float]:
        u = 1 - t
        return (u * u * x1 + 2 * t * u * cx + t * t * x2, u * u * y1 + 2 * t * u * cy + t * t * y2)

    for k in range(9):
        for t in (prefer - 0.05 * k, prefer + 0.05 * k):
            if not 0.15 <= t <= 0.85:
                continue
            x, y = at(t)
            if not blockers.contains(ShapelyPoint(x, y)):
                return x, y
    return at(prefer)


def _steps_label(steps: list[int]) -> str:
    if len(steps) <= 4:
        return ", ".join(map(str, steps))
    return ", ".join(map(str, steps[:3])) + f", … ({len(steps)}×)"


def plot_map(
    playbook: Playbook,
    trace: Trace | None,
    path: str | Path,
    *,
    formats: Formats = ("png", "svg"),
    hub_as_background: bool = True,
) -> tuple[Path, ...]:
    """Draw the playbook's map and, given a trace, the vehicle's path through it.

    Regions are drawn from their polygons; regions without one are laid out on a circle
    around the hub (and dotted lines show their adjacency). With ``hub_as_background``
    the hub is the light area behind the others (the star map's general airspace), drawn
    first. The path joins a point in each region of ``trace.regions_visited`` in order;
    each leg is an arrow labelled with the steps at which the vehicle arrives by it (a leg
    flown again is labelled once, with all its steps); start and end are marked. Files
    as for :func:`plot_timeline`.
    """
    hub = playbook.hub
    shapes, automatic = _layout(playbook, hub_as_background)
    names = [r.name for r in playbook.regions]
    background = hub_as_background and hub in shapes

    visits: list[tuple[str, int]] = []  # (region, step of arrival; -1: the start)
    if trace is not None:
        # the path starts where the vehicle starts (the playbook's `start`), before the
        # step-0 move, not at the step-0 output
        if playbook.start in {r.name for r in playbook.regions}:
            visits.append((playbook.start, -1))
        for s in trace.steps:
            if not visits or visits[-1][0] != s.region:
                visits.append((s.region, s.step))
        unknown = sorted({r for r, _ in visits if r not in shapes})
        if unknown:
            raise ValueError(
                f"trace visits regions not in playbook {playbook.name!r}: {', '.join(unknown)}"
            )

    everything = unary_union(list(shapes.values())) if shapes else ShapelyPoint(0, 0)
    minx, miny, maxx, maxy = everything.bounds
    w, h = max(maxx - minx, 1e-9), max(maxy - miny, 1e-9)
    pad = 0.04 * max(w, h)
    fig_w = 9.0
    fig_h = min(11.0, max(4.5, fig_w * (h + 2 * pad) / (w + 2 * pad) + 0.5))
    fig = _new_figure(fig_w, fig_h)
    ax = fig.add_subplot()
    ax.set_aspect("equal")

    colours: dict[str, str] = {}
    for name in names:
        if not (name == hub and background):
            colours[name] = _REGION_COLOURS[len(colours) % len(_REGION_COLOURS)]

    nodes, label_top = _nodes(shapes, hub, background)

    # Adjacency, only where there is no geometry to show it.
    if automatic:
        seen: set[frozenset[str]] = set()
        for a, near in playbook.adjacency:
            for b in near:
                pair = frozenset((a, b))
                if a == b or pair in seen or a not in nodes or b not in nodes:
                    continue
                seen.add(pair)
                if background and hub in pair:
                    continue
                pa, pb = nodes[a], nodes[b]
                ax.plot([pa.x, pb.x], [pa.y, pb.y], color="#b0b0b0", lw=1.0, ls=":", zorder=1.5)

    for name in [hub, *(n for n in names if n != hub)]:
        if name not in shapes:
            continue
        if name == hub and background:
            _draw_shape(
                ax, shapes[name], facecolor=_HUB_FILL, edgecolor=_HUB_EDGE, lw=1.2, zorder=0.5
            )
        else:
            c = colours[name]
            _draw_shape(ax, shapes[name], facecolor=c, edgecolor="none", alpha=0.33, zorder=1)
            _draw_shape(ax, shapes[name], facecolor="none", edgecolor=c, lw=1.6, zorder=1.1)

    label_box = {"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.6}
    for r in playbook.regions:
        if r.name not in shapes:
            continue
        is_hub_bg = r.name == hub and background
        hang = is_hub_bg or label_top.get(r.name, True)
        x, y, ha = _label_spot(r.name, shapes, hub, background, hang)
        desc = textwrap.fill(r.description, 28) if r.description else ""
        name_style: dict[str, Any] = {
            "fontsize": 10,
            "fontweight": "bold",
            "color": "#44505c" if is_hub_bg else "#1a1a1a",
            "fontstyle": "italic" if is_hub_bg else "normal",
            "bbox": label_box,
            "zorder": 6,
            "ha": ha,
            "textcoords": "offset points",
        }
        desc_style: dict[str, Any] = {
            "fontsize": 7,
            "color": "#4a4a4a",
            "linespacing": 1.15,
            "bbox": label_box,
            "zorder": 6,
            "ha": ha,
            "textcoords": "offset points",
        }
        dx = 4 if ha == "left" else 0
        rel = 0.5 if ha == "center" else 0.0
        if hang:
            name_t = ax.annotate(r.name, (x, y), xytext=(dx, -5), va="top", **name_style)
            if desc:
                ax.annotate(
                    desc, (rel, 0.0), xycoords=name_t, xytext=(0, -2), va="top", **desc_style
                )
        elif desc:
            desc_t = ax.annotate(desc, (x, y), xytext=(dx, 5), va="bottom", **desc_style)
            ax.annotate(
                r.name, (rel, 1.0), xycoords=desc_t, xytext=(0, 2), va="bottom", **name_style
            )
        else:
            ax.annotate(r.name, (x, y), xytext=(dx, 5), va="bottom", **name_style)

    # The path: one arrow per directed leg, labelled with the steps it is flown.
    if visits:
        blockers = unary_union(
            [sh for n, sh in shapes.items() if not (n == hub and background)] or [box(0, 0, 0, 0)]
        )
        legs: dict[tuple[str, str], list[int]] = {}
        for (a, _), (b, arrival) in itertools.pairwise(visits):
            legs.setdefault((a, b), []).append(arrival)
        for (a, b), at in legs.items():
            (x1, y1), (x2, y2) = (nodes[a].x, nodes[a].y), (nodes[b].x, nodes[b].y)
            both_ways = (b, a) in legs
            rad = 0.25 if both_ways else 0.15
            ax.add_patch(
                FancyArrowPatch(
                    (x1, y1),
                    (x2, y2),
                    connectionstyle=f"arc3,rad={rad}",
                    arrowstyle="-|>,head_length=7,head_width=3.5",
                    color=_PATH_COLOUR,
                    lw=1.5,
                    shrinkA=7,
                    shrinkB=7,
                    zorder=4,
                )
            )
            mx, my = _badge_spot(
                (x1, y1), (x2, y2), rad, blockers, prefer=0.35 if both_ways else 0.5
            )
            ax.text(
                mx,
                my,
                _steps_label(at),
                fontsize=7.5,
                ha="center",
                va="center",
                color="white",
                fontweight="bold",
                bbox={
                    "boxstyle": "round,pad=0.3,rounding_size=0.7",
                    "fc": _PATH_COLOUR,
                    "ec": "white",
                    "lw": 0.8,
                },
                zorder=7,
            )
        for name in {r for r, _ in visits}:
            ax.plot([nodes[name].x], [nodes[name].y], "o", ms=4.5, color=_PATH_COLOUR, zorder=4.5)
        first, last = visits[0][0], visits[-1][0]
        ax.plot(
            [nodes[first].x],
            [nodes[first].y],
            "o",
            ms=12,
            mfc="#2ecc71",
            mec="white",
            mew=1.5,
            zorder=5.5,
            ls="none",
            label=f"start ({first})" if visits[0][1] < 0 else f"start (step {visits[0][1]})",
        )
        if trace is not None and len(visits) > 1:
            ax.plot(
                [nodes[last].x],
                [nodes[last].y],
                "s",
                ms=9,
                mfc=_EVENT_COLOUR,
                mec="white",
                mew=1.5,
                zorder=5.5,
                ls="none",
                label=f"end (step {trace.steps[-1].step})",
            )
        ax.plot(
            [],
            [],
            color=_PATH_COLOUR,
            lw=1.5,
            marker=">",
            ms=5,
            label="path (labels: step of arrival)",
        )
        fig.legend(loc="outside lower center", ncol=3, fontsize=8, frameon=False)

    ax.set_xlim(minx - pad, maxx + pad)
    ax.set_ylim(miny - pad, maxy + pad)
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)
    title = playbook.name if trace is None else f"{playbook.name}: {trace.title}"
    ax.set_title(title, fontsize=11, loc="left", fontweight="bold")
    return _save(fig, path, formats)
