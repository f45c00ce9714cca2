"""Lengths of route legs, exactly as the continuous simulator's router flies them.

A route (:meth:`playcall.sim.continuous.RegionMap.route`) runs inside one region at a
time and crosses into the next one at one of finitely many crossing points of their
shared boundary, between the two regions' waypoints next to it. Inside a region, a leg
from a to b (both first moved to the region shrunk by the router's margin) is straight
when the segment stays in the region's flyable polygon, else the shortest path through
the shrunk region's vertices (the bend points), else straight. :class:`RegionLegs`
computes those lengths for whole arrays of start and end points at once (NumPy and
vectorised shapely), so that a derivation can take the worst case over every crossing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import MultiPoint
from shapely.geometry import Point as ShapelyPoint

from playcall.sim.continuous import RegionMap

Array = NDArray[np.float64]
Point = tuple[float, float]


def _segments(a: Array, b: Array) -> Any:
    """Every segment from a row of ``a`` to a row of ``b``, as an (n, m) array."""
    n, m = len(a), len(b)
    starts = np.repeat(a[:, None, :], m, axis=1)
    ends = np.repeat(b[None, :, :], n, axis=0)
    coords = np.stack([starts, ends], axis=2).reshape(n * m, 2, 2)
    return shapely.linestrings(coords).reshape(n, m)


def distances(a: Array, b: Array) -> Array:
    """Euclidean distances between the rows of ``a`` and of ``b``: an (n, m) array."""
    diff = a[:, None, :] - b[None, :, :]
    result: Array = np.sqrt((diff**2).sum(axis=2))
    return result


def points(values: list[Point] | tuple[Point, ...]) -> Array:
    """A list of points as an (n, 2) array (an empty list as a (0, 2) array)."""
    return np.asarray(values, dtype=float).reshape(-1, 2)


@dataclass(frozen=True, slots=True)
class Sampled:
    """Start points of a region and how much the worst case over the region may exceed
    the worst case over them: ``slack`` (0 when the points are exact: the vertices of a
    convex region, where a distance to a fixed point is largest)."""

    points: Array
    slack: float
    exact: bool


class RegionLegs:
    """The router's leg lengths inside one region of a :class:`RegionMap`."""

    def __init__(self, regions: RegionMap, region: str) -> None:
        self.regions = regions
        self.region = region
        nodes, edges, test = regions.leg_graph(region)
        self.test = test
        self.nodes = points(nodes)
        k = len(nodes)
        pair = np.full((k, k), np.inf)
        for i, near in enumerate(edges):
            pair[i, i] = 0.0
            for j in near:
                pair[i, j] = float(np.hypot(*(self.nodes[i] - self.nodes[j])))
        for via in range(k):  # Floyd-Warshall: k is the number of bend points (small)
            pair = np.minimum(pair, pair[:, via, None] + pair[None, via, :])
        self.pair = pair
        inner = regions.flyable(region)
        self.inner = inner
        area = regions.areas[region]
        # how far a point of the region can be from the shrunk region (the first step)
        self.band = float(area.hausdorff_distance(inner)) if not inner.is_empty else 0.0
        hull = inner.convex_hull
        self.convex = bool(
            inner.geom_type == "Polygon"
            and not list(inner.interiors)
            and hull.area - inner.area <= 1e-9 * max(hull.area, 1e-12)
        )

    def lengths(self, a: Array, b: Array) -> Array:
        """The router's path length from every row of ``a`` to every row of ``b`` (all
        points of the shrunk region): an (n, m) array."""
        if len(a) == 0 or len(b) == 0:
            return np.zeros((len(a), len(b)))
        straight = distances(a, b)
        direct = np.asarray(shapely.covers(self.test, _segments(a, b)), dtype=bool)
        direct |= straight <= 1e-12
        if not len(self.nodes) or bool(direct.all()):
            return straight
        out = straight.copy()
        rows = np.flatnonzero(~direct.all(axis=1))
        cols = np.flatnonzero(~direct.all(axis=0))
        sub_a, sub_b = a[rows], b[cols]
        seen_a = np.asarray(shapely.covers(self.test, _segments(sub_a, self.nodes)), dtype=bool)
        seen_b = np.asarray(shapely.covers(self.test, _segments(self.nodes, sub_b)), dtype=bool)
        first = np.where(seen_a, distances(sub_a, self.nodes), np.inf)  # (n', k)
        last = np.where(seen_b, distances(self.nodes, sub_b), np.inf)  # (k, m')
        to_node = (first[:, :, None] + self.pair[None, :, :]).min(axis=1)  # (n', k)
        via = (to_node[:, :, None] + last[None, :, :]).min(axis=1)  # (n', m')
        block = out[np.ix_(rows, cols)]
        blocked = ~direct[np.ix_(rows, cols)]
        found = np.isfinite(via)
        block = np.where(blocked & found, via, block)  # no path inside: straight
        out[np.ix_(rows, cols)] = block
        return out

    def starts(self, spacing: float) -> Sampled:
        """Points to take the worst start over: the shrunk region's vertices when it is
        convex (a path from anywhere in it to a fixed point is then straight, and the
        longest straight line to a point ends at a vertex), else a grid of ``spacing``
        plus the vertices and boundary points every ``spacing``, with ``spacing`` as
        slack (a start between grid points is at most that much farther)."""
        vertices = self.nodes if len(self.nodes) else points([self.regions.interior(self.region)])
        if self.convex:
            return Sampled(vertices, 0.0, True)
        minx, miny, maxx, maxy = self.inner.bounds
        xs = np.arange(minx, maxx + spacing, spacing)
        ys = np.arange(miny, maxy + spacing, spacing)
        grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        inside = np.asarray(shapely.covers(self.inner, shapely.points(grid)), dtype=bool)
        boundary = self.inner.boundary
        count = max(2, int(boundary.length / spacing))
        rim = [boundary.interpolate(i / count, normalized=True) for i in range(count)]
        rim_points = points([(float(p.x), float(p.y)) for p in rim])
        return Sampled(np.concatenate([vertices, grid[inside], rim_points]), spacing, False)


def farthest_vertex(area: Any, target: Any) -> tuple[Point, float]:
    """The vertex of ``area`` farthest (straight line) from the convex hull of
    ``target``, and that distance: no path from that vertex to ``target`` is shorter,
    and no point of ``area`` is farther from the hull (a distance to a convex set is a
    convex function: its largest value on a polygon is at a vertex)."""
    hull = target.convex_hull
    best: tuple[Point, float] = ((0.0, 0.0), -1.0)
    coords = MultiPoint(list(_vertices(area)))
    for p in coords.geoms:
        d = float(hull.distance(ShapelyPoint(p.x, p.y)))
        if d > best[1]:
            best = ((float(p.x), float(p.y)), d)
    return best


def _vertices(geometry: Any) -> list[Point]:
    parts = list(geometry.geoms) if hasattr(geometry, "geoms") else [geometry]
    out: list[Point] = []
    for part in parts:
        if part.is_empty or not hasattr(part, "exterior"):
            continue
        for ring in (part.exterior, *part.interiors):
            out.extend((float(x), float(y)) for x, y in list(ring.coords)[:-1])
    return out
