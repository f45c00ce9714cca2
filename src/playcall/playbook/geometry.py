"""Region polygons: validity, and adjacency derived from shared boundaries (shapely).

``adjacency: geometry`` makes two regions adjacent when their boundaries share a piece
longer than the tolerance; touching only at a corner (or at a few points) does not
count. Two polygons overlap when their intersection has an area larger than
``tolerance × map size``. The map size is the larger side of the bounding box of all
polygons, and the default tolerance is 1e-6 of it.

The hub is "everything else": its area is its polygon minus the other regions, so the
other regions may be drawn inside it. If the hub has no polygon, its area is the
complement of the other regions inside a frame slightly larger than the map. Either way
the hub is adjacent to exactly the regions whose boundary it shares (so a region
enclosed by other regions is not adjacent to the hub), and it never overlaps anything.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import shapely
from shapely.geometry import Polygon, box
from shapely.ops import unary_union
from shapely.validation import explain_validity

from playcall.playbook.model import Point

DEFAULT_RELATIVE_TOLERANCE = 1e-6
MAX_COORDINATE = 1e12
"""Coordinates are limited so that areas and tolerances stay far from overflow."""


@contextmanager
def _quiet() -> Iterator[None]:
    """GEOS/numpy may warn on degenerate input; the caller reports problems itself."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def polygon_problem(points: Sequence[Point]) -> str | None:
    """Why ``points`` is not a valid simple polygon, or None if it is."""
    distinct = list(dict.fromkeys(points))
    if len(distinct) < 3:
        return f"a polygon needs at least 3 distinct points, this one has {len(distinct)}"
    if not all(math.isfinite(c) and abs(c) <= MAX_COORDINATE for p in points for c in p):
        return f"polygon coordinates must be finite numbers of at most {MAX_COORDINATE:g}"
    try:
        with _quiet():
            poly = Polygon(points)
            valid = bool(poly.is_valid)
            area = float(poly.area)
            reason = "" if valid else explain_validity(poly)
    except (ValueError, shapely.errors.GEOSException) as exc:  # pragma: no cover
        return f"not a polygon: {exc}"
    if not valid:
        return f"not a simple polygon ({reason}): its edges must not cross or touch"
    if area <= 0.0:
        return "the polygon has zero area (its points are collinear)"
    return None


@dataclass(frozen=True, slots=True)
class Overlap:
    first: str
    second: str
    area: float


@dataclass(frozen=True, slots=True)
class DerivedMap:
    neighbours: dict[str, set[str]]
    overlaps: tuple[Overlap, ...]
    tolerance: float  # the length tolerance actually used


def map_size(polygons: Mapping[str, Sequence[Point]]) -> float:
    xs = [x for pts in polygons.values() for x, _ in pts]
    ys = [y for pts in polygons.values() for _, y in pts]
    if not xs:
        return 0.0
    return max(max(xs) - min(xs), max(ys) - min(ys))


def _shared_length(a: shapely.Geometry, b: shapely.Geometry, tol: float) -> float:
    try:
        snapped = shapely.snap(a, b, tol)
        return float(snapped.boundary.intersection(b.boundary).length)
    except shapely.errors.GEOSException:  # pragma: no cover - snapping broke validity
        return float(a.boundary.intersection(b.boundary).length)


def _overlap_area(a: shapely.Geometry, b: shapely.Geometry, tol: float) -> float:
    try:
        snapped = shapely.snap(a, b, tol)
        return float(snapped.intersection(b).area)
    except shapely.errors.GEOSException:  # pragma: no cover
        return float(a.intersection(b).area)


def derive_adjacency(
    polygons: Mapping[str, Sequence[Point]],
    regions: Sequence[str],
    hub: str,
    tolerance: float | None,
) -> DerivedMap:
    """Neighbours of every region in ``regions`` from the (valid) ``polygons``.

    Every region but possibly the hub must have a polygon in ``polygons``.
    """
    with _quiet():
        return _derive(polygons, regions, hub, tolerance)


def _derive(
    polygons: Mapping[str, Sequence[Point]],
    regions: Sequence[str],
    hub: str,
    tolerance: float | None,
) -> DerivedMap:
    size = map_size(polygons)
    tol = tolerance if tolerance is not None else DEFAULT_RELATIVE_TOLERANCE * size
    area_tol = tol * size
    shapes = _areas(polygons, hub, size)
    neighbours: dict[str, set[str]] = {r: set() for r in regions}
    overlaps: list[Overlap] = []
    names = [r for r in regions if r in shapes]
    for i, j in _near_pairs([shapes[n] for n in names], tol):
        a, b = names[i], names[j]
        ga, gb = shapes[a], shapes[b]
        area = _overlap_area(ga, gb, tol)
        if area > area_tol:
            overlaps.append(Overlap(a, b, area))
            continue
        if _shared_length(ga, gb, tol) > tol:
            neighbours[a].add(b)
            neighbours[b].add(a)
    return DerivedMap(neighbours, tuple(overlaps), tol)


def _near_pairs(geometries: Sequence[shapely.Geometry], tol: float) -> list[tuple[int, int]]:
    """The index pairs ``(i, j)``, ``i < j``, in order, of the geometries at most ``2 tol``
    apart: the only pairs that can overlap or share a border, since snapping moves points
    by at most ``tol``. A spatial index finds them without comparing every pair (a map of
    500 regions has 124,750 pairs but a few thousand near ones)."""
    if len(geometries) < 2:
        return []
    tree = shapely.STRtree(list(geometries))
    left, right = tree.query(list(geometries), predicate="dwithin", distance=2 * tol)
    return sorted({(int(i), int(j)) for i, j in zip(left, right, strict=True) if i < j})


def _areas(
    polygons: Mapping[str, Sequence[Point]], hub: str | None, size: float
) -> dict[str, shapely.Geometry]:
    """The area of every drawn region; the hub's is everything else (its polygon, or a
    frame slightly larger than the map, minus the others). ``hub=None``: no hub area."""
    shapes: dict[str, shapely.Geometry] = {n: Polygon(p) for n, p in polygons.items()}
    others = [g for n, g in shapes.items() if n != hub]
    if hub is not None and others:
        union = unary_union(others)
        if hub in shapes:
            shapes[hub] = shapes[hub].difference(union)
        else:
            minx, miny, maxx, maxy = union.bounds
            margin = max(size, 1.0) * 0.1
            frame = box(minx - margin, miny - margin, maxx + margin, maxy + margin)
            shapes[hub] = frame.difference(union)
    return shapes


@dataclass(frozen=True, slots=True)
class Contacts:
    """How drawn regions meet, for comparing an explicit adjacency with the drawing.

    ``borders``: pairs whose boundaries share a piece longer than the tolerance (what
    ``adjacency: geometry`` calls adjacent), with that length. ``apart``: pairs farther
    apart than the tolerance, with their distance. Pairs in neither touch only at a
    corner or overlap (``overlapping_pairs`` reports those); they are not judged.
    """

    borders: dict[frozenset[str], float]
    apart: dict[frozenset[str], float]
    tolerance: float


def contacts(polygons: Mapping[str, Sequence[Point]], hub: str | None) -> Contacts:
    """The :class:`Contacts` of the (valid) ``polygons``, with the default tolerance (1e-6
    of the map's size). With ``hub`` the hub is everything else, as in
    :func:`derive_adjacency`; pass ``hub=None`` when some region is not drawn (the hub's
    area is then unknown) and leave the hub out of ``polygons``."""
    with _quiet():
        size = map_size(polygons)
        tol = DEFAULT_RELATIVE_TOLERANCE * size
        shapes = _areas(polygons, hub, size)
        names = list(shapes)
        borders: dict[frozenset[str], float] = {}
        apart: dict[frozenset[str], float] = {}
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                ga, gb = shapes[a], shapes[b]
                pair = frozenset((a, b))
                distance = float(ga.distance(gb))
                if distance > tol:
                    apart[pair] = distance
                    continue
                if _overlap_area(ga, gb, tol) > tol * size:
                    continue
                shared = _shared_length(ga, gb, tol)
                if shared > tol:
                    borders[pair] = shared
        return Contacts(borders, apart, tol)


def overlapping_pairs(polygons: Mapping[str, Sequence[Point]], hub: str | None) -> list[Overlap]:
    """Pairs of non-hub polygons that overlap (for the warning of star/explicit maps)."""
    size = map_size(polygons)
    tol = DEFAULT_RELATIVE_TOLERANCE * size
    shapes = {n: Polygon(p) for n, p in polygons.items() if n != hub}
    names = list(shapes)
    out: list[Overlap] = []
    with _quiet():
        for i, j in _near_pairs([shapes[n] for n in names], tol):
            a, b = names[i], names[j]
            area = _overlap_area(shapes[a], shapes[b], tol)
            if area > tol * size:
                out.append(Overlap(a, b, area))
    return out
