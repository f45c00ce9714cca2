"""The timeline and map pictures: files written, non-trivial, text searchable in SVG."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from playcall.playbook.model import Playbook, Region
from playcall.sim.plots import plot_map, plot_timeline
from playcall.sim.trace import Lanes, Trace, TraceStep

LANES = Lanes(
    plays=("TrackTargetBC", "SearchForest"),
    mission_sensors=("Target",),
    health_sensors=("Fuel", "Sensor"),
    behaviors=("SearchArea", "TrackTarget", "Refuel"),
    regions=("R_o", "R_CS", "R_BC", "R_F"),
)

REGIONS = (
    Region("R_o", ((0, 0), (20, 0), (20, 12), (0, 12)), "general airspace"),
    Region("R_CS", ((1, 1), (4, 1), (4, 4), (1, 4)), "UAV ground control station"),
    Region("R_BC", ((6, 1), (10, 1), (10, 4), (6, 4)), "building complex"),
    Region("R_F", ((13, 6), (19, 6), (19, 11), (13, 11)), "forest"),
)
STAR = (
    ("R_o", ("R_CS", "R_BC", "R_F")),
    ("R_CS", ("R_o",)),
    ("R_BC", ("R_o",)),
    ("R_F", ("R_o",)),
)


def playbook(regions: tuple[Region, ...] = REGIONS) -> Playbook:
    return Playbook(
        name="isr-test",
        vehicles=("uav-1",),
        hub="R_o",
        regions=regions,
        adjacency=STAR,
        adjacency_mode="star",
        start="R_o",
        behaviors=(),
        sensors=(),
        plays=(),
    )


def step(
    i: int,
    region: str,
    behaviors: tuple[str, ...] = (),
    *,
    play: str | None = "TrackTargetBC",
    target: bool = False,
    fuel: bool = True,
    events: tuple[str, ...] = (),
) -> TraceStep:
    sensors = (("Target", target), ("Fuel", fuel), ("Sensor", True))
    return TraceStep(i, play, sensors, region, behaviors, events=events)


def fig4(with_events: bool = True) -> Trace:
    """Fig. 4 of the paper: target found, then low fuel, refuel at R_CS, back to R_BC."""
    ev = (lambda *e: e) if with_events else (lambda *e: ())
    steps = (
        step(0, "R_o", play=None),
        step(1, "R_o"),
        step(2, "R_BC"),
        step(3, "R_BC", ("SearchArea",)),
        step(4, "R_BC", ("TrackTarget",), target=True),
        step(
            5, "R_BC", ("TrackTarget",), target=True, fuel=False, events=ev("assumption-violation")
        ),
        step(6, "R_o", target=True, fuel=False, events=ev("fallback")),
        step(7, "R_CS", fuel=False),
        step(8, "R_CS", ("Refuel",), fuel=False),
        step(9, "R_o"),
        step(10, "R_BC"),
        step(11, "R_BC", ("SearchArea",), events=ev("fallback", "assumption-violation")),
    )
    return Trace("Fig. 4: target, then low fuel", LANES, steps)


def png(path: Path) -> np.ndarray:
    img = matplotlib.image.imread(str(path))
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    return np.asarray(img[:, :, :3])


def assert_nontrivial(path: Path, *, min_w: int = 600, min_h: int = 400) -> np.ndarray:
    rgb = png(path)
    h, w, _ = rgb.shape
    assert w >= min_w and h >= min_h, (w, h)
    q = (rgb * 255).round().astype(np.uint32)
    packed = (q[:, :, 0] << 16) | (q[:, :, 1] << 8) | q[:, :, 2]
    colours, counts = np.unique(packed, return_counts=True)
    assert len(colours) > 50
    assert counts.max() / counts.sum() < 0.9  # not mostly one colour
    return rgb


def red_pixels(rgb: np.ndarray) -> int:
    r, g, b = rgb[:, :, 0], rgb[:, :, 1], rgb[:, :, 2]
    return int(np.count_nonzero((r > 0.75) & (g < 0.3) & (b < 0.3)))


def svg_texts(path: Path) -> str:
    root = ET.parse(path).getroot()
    assert root.tag.endswith("svg")
    return " ".join("".join(el.itertext()) for el in root.iter() if el.tag.endswith("text"))


# --- timeline ----------------------------------------------------------------------


def test_timeline_writes_png_and_svg(tmp_path: Path) -> None:
    out = plot_timeline(fig4(), tmp_path / "fig4")
    assert out == (tmp_path / "fig4.png", tmp_path / "fig4.svg")
    assert all(p.is_file() and p.stat().st_size > 0 for p in out)
    assert_nontrivial(out[0])
    texts = svg_texts(out[1])
    for name in (
        *LANES.plays,
        *LANES.mission_sensors,
        *LANES.health_sensors,
        *LANES.behaviors,
        *LANES.regions,
    ):
        assert name in texts
    assert "Fig. 4: target, then low fuel" in texts
    for group in ("plays", "mission sensors", "health sensors", "behaviors", "regions"):
        assert group in texts


def test_timeline_suffix_is_stripped_and_formats_chosen(tmp_path: Path) -> None:
    out = plot_timeline(fig4(), tmp_path / "t.svg", formats=("svg",))
    assert out == (tmp_path / "t.svg",)
    out = plot_timeline(fig4(), str(tmp_path / "sub" / "t.png"), formats=["png", "pdf"])
    assert out == (tmp_path / "sub" / "t.png", tmp_path / "sub" / "t.pdf")
    assert out[1].read_bytes().startswith(b"%PDF")
    # A dot that is not a picture suffix is part of the name.
    out = plot_timeline(fig4(), tmp_path / "run.v2", formats=("png",))
    assert out == (tmp_path / "run.v2.png",)


def test_timeline_events_are_marked_in_red(tmp_path: Path) -> None:
    (with_png, with_svg) = plot_timeline(fig4(True), tmp_path / "with")
    (without_png, without_svg) = plot_timeline(fig4(False), tmp_path / "without")
    assert red_pixels(png(without_png)) == 0
    assert red_pixels(png(with_png)) > 50
    texts = svg_texts(with_svg)
    assert "assumption-violation" in texts and "fallback" in texts
    assert "fallback" not in svg_texts(without_svg)


def test_timeline_bars_follow_the_trace(tmp_path: Path) -> None:
    """A lane that is never true draws no bar: fewer coloured pixels than a busy one."""
    busy = fig4()
    idle = Trace(
        busy.title,
        busy.lanes,
        tuple(
            TraceStep(s.step, None, tuple((n, False) for n, _ in s.sensors), "R_o", ())
            for s in busy.steps
        ),
    )
    a, b = (
        plot_timeline(busy, tmp_path / "busy", formats=("png",))[0],
        plot_timeline(idle, tmp_path / "idle", formats=("png",))[0],
    )

    def saturated(rgb: np.ndarray) -> int:
        return int(np.count_nonzero(rgb.max(axis=2) - rgb.min(axis=2) > 0.4))

    assert saturated(png(a)) > saturated(png(b)) * 2


@pytest.mark.parametrize(("n_steps", "n_lanes"), [(10, 6), (60, 21)])
def test_timeline_sizes_with_steps_and_lanes(tmp_path: Path, n_steps: int, n_lanes: int) -> None:
    k = n_lanes // 5
    lanes = Lanes(
        plays=tuple(f"P{i}" for i in range(k)),
        mission_sensors=tuple(f"M{i}" for i in range(k)),
        health_sensors=tuple(f"H{i}" for i in range(k)),
        behaviors=tuple(f"B{i}" for i in range(k)),
        regions=tuple(f"R{i}" for i in range(n_lanes - 4 * k)),
    )
    sensors = (*lanes.mission_sensors, *lanes.health_sensors)
    steps = tuple(
        TraceStep(
            i,
            lanes.plays[i % k],
            tuple((s, (i + j) % 3 != 0) for j, s in enumerate(sensors)),
            lanes.regions[(i // 3) % len(lanes.regions)],
            tuple(b for j, b in enumerate(lanes.behaviors) if (i + j) % 4 == 0),
            events=("fallback",) if i % 7 == 3 else (),
        )
        for i in range(n_steps)
    )
    (p,) = plot_timeline(Trace(f"{n_steps} steps", lanes, steps), tmp_path / "t", formats=("png",))
    rgb = assert_nontrivial(p)
    h, w, _ = rgb.shape
    # Taller with more lanes, and every lane at least ~30 px high at 150 dpi.
    assert h >= 30 * n_lanes
    if n_steps == 60:
        assert w >= 2000


def test_timeline_of_an_empty_trace(tmp_path: Path) -> None:
    out = plot_timeline(Trace("nothing yet", LANES, ()), tmp_path / "empty")
    assert all(p.stat().st_size > 0 for p in out)
    assert "nothing yet" in svg_texts(out[1])


def test_unknown_format_is_refused_and_nothing_left_behind(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="format"):
        plot_timeline(fig4(), tmp_path / "x", formats=("png", "bmpx"))
    with pytest.raises(ValueError, match="format"):
        plot_timeline(fig4(), tmp_path / "x", formats=())
    assert list(tmp_path.iterdir()) == []


def test_write_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A failure while writing leaves the old file intact and no temporary file."""
    target = tmp_path / "fig.png"
    target.write_bytes(b"old")
    real = os.replace

    def boom(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        plot_timeline(fig4(), target, formats=("png",))
    monkeypatch.setattr(os, "replace", real)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]
    # And a normal write replaces it.
    plot_timeline(fig4(), target, formats=("png",))
    assert target.read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]


# --- map -----------------------------------------------------------------------------


def test_map_with_polygons_and_path(tmp_path: Path) -> None:
    out = plot_map(playbook(), fig4(), tmp_path / "map")
    assert out == (tmp_path / "map.png", tmp_path / "map.svg")
    assert_nontrivial(out[0])
    texts = svg_texts(out[1])
    for r in REGIONS:
        assert r.name in texts
        assert r.description in texts.replace("\n", " ")
    # Legs are labelled with the steps of arrival; R_o -> R_BC is flown at 2 and 10.
    assert "2, 10" in texts
    assert "7" in texts and "start (R_o)" in texts


def test_map_starts_at_the_playbooks_start_not_the_step_0_output(tmp_path: Path) -> None:
    """A vehicle in R_o called to R_BC at step 0 is in R_BC at step 0: the path starts in
    R_o (the playbook's `start`) and its first leg, to R_BC, is labelled 0."""
    called = Trace("called at once", LANES, (step(0, "R_BC"), step(1, "R_BC", ("SearchArea",))))
    (svg,) = plot_map(playbook(), called, tmp_path / "m", formats=("svg",))
    texts = svg_texts(svg)
    assert "start (R_o)" in texts
    assert "0" in texts.split()


def test_map_without_trace(tmp_path: Path) -> None:
    (p, s) = plot_map(playbook(), None, tmp_path / "m")
    assert_nontrivial(p)
    texts = svg_texts(s)
    assert "isr-test" in texts and "start" not in texts


@pytest.mark.parametrize("background", [True, False])
def test_map_without_polygons_is_laid_out(tmp_path: Path, background: bool) -> None:
    bare = tuple(Region(r.name, None, r.description) for r in REGIONS)
    (p, s) = plot_map(playbook(bare), fig4(), tmp_path / "bare", hub_as_background=background)
    assert_nontrivial(p)
    texts = svg_texts(s)
    for r in REGIONS:
        assert r.name in texts


def test_map_with_some_polygons_missing(tmp_path: Path) -> None:
    mixed = (
        Region("R_o", None, "general airspace"),
        REGIONS[1],
        Region("R_BC", None, "building complex"),
        REGIONS[3],
    )
    (p, s) = plot_map(playbook(mixed), fig4(), tmp_path / "mixed")
    assert_nontrivial(p)
    assert all(r.name in svg_texts(s) for r in mixed)


def test_map_hub_is_drawn_first_and_lighter(tmp_path: Path) -> None:
    """The background hub covers most of the picture in a light colour."""
    (p,) = plot_map(playbook(), None, tmp_path / "m", formats=("png",))
    rgb = png(p)
    light_grey_blue = (np.abs(rgb[:, :, 0] - 0xEE / 255) < 0.02) & (
        np.abs(rgb[:, :, 2] - 0xF4 / 255) < 0.02
    )
    assert np.count_nonzero(light_grey_blue) > 0.2 * rgb.shape[0] * rgb.shape[1]


def test_map_rejects_trace_of_another_map(tmp_path: Path) -> None:
    other = Trace("x", LANES, (step(0, "R_o"), step(1, "Nowhere")))
    with pytest.raises(ValueError, match="Nowhere"):
        plot_map(playbook(), other, tmp_path / "m")
    assert list(tmp_path.iterdir()) == []
