"""An explicit adjacency is compared with the regions' polygons: both directions.

A listed pair whose polygons do not touch warns ``adjacent-not-touching`` at the entry
that lists it; a pair whose polygons share a border but is not listed warns
``touching-not-adjacent`` at the region's entry. Corners, hairline gaps within the
tolerance, star maps and undrawn regions are not judged.
"""

from __future__ import annotations

from playcall.errors import Diagnostic
from playcall.playbook import parse_playbook, render_warning

from .conftest import ROOT

HARBOR = ROOT / "examples" / "harbor" / "playbook.yaml"
CODES = ("adjacent-not-touching", "touching-not-adjacent")

# Three squares in a row, A | B | C, and D one unit above B (apart from everything);
# the hub H has no polygon: it is everything else.
MAP = """\
playbook: map
vehicles: [v1]
hub: H
regions:
  H: {}
  A: {polygon: [[0, 0], [1, 0], [1, 1], [0, 1]]}
  B: {polygon: [[1, 0], [2, 0], [2, 1], [1, 1]]}
  C: {polygon: [[2, 0], [3, 0], [3, 1], [2, 1]]}
  D: {polygon: [[1, 2], [2, 2], [2, 3], [1, 3]]}
adjacency:
  H: [A, B, C, D]
  A: [H, B]
  B: [H, A, C]
  C: [H, B]
  D: [H]
behaviors: {Look: {task: AreaSearchTask}}
plays: {Watch: {behavior_1: Look, region_1: D, health: []}}
"""


def mismatches(text: str) -> list[Diagnostic]:
    playbook = parse_playbook(text, "map.yaml")
    return [w for w in playbook.warnings if w.code in CODES]


def test_a_consistent_map_and_the_shipped_harbor_give_no_warning() -> None:
    assert mismatches(MAP) == []
    assert mismatches(HARBOR.read_text(encoding="utf-8")) == []


def test_listed_neighbours_whose_polygons_do_not_touch() -> None:
    text = MAP.replace("  B: [H, A, C]\n", "  B: [H, A, C, D]\n").replace(
        "  D: [H]\n", "  D: [H, B]\n"
    )
    (warning,) = mismatches(text)
    assert warning.code == "adjacent-not-touching"
    assert warning.location.line == 13  # adjacency.B, the entry listing D
    assert warning.location.field == "adjacency.B[3]"
    assert "adjacency lists B and D as neighbours" in warning.message
    assert "adjacency.B, line 13; adjacency.D, line 15" in warning.message
    assert "do not touch (1 apart)" in warning.message
    assert "remove D from adjacency.B and B from adjacency.D" in warning.fix
    assert ": warning [adjacency.B[3]]" in render_warning(warning)
    assert warning.severity == "warning"  # a warning by itself, not only when rendered
    assert warning.render() == render_warning(warning)


def test_polygons_sharing_a_border_that_adjacency_does_not_list() -> None:
    text = MAP.replace("  B: [H, A, C]\n", "  B: [H, A]\n").replace("  C: [H, B]\n", "  C: [H]\n")
    (warning,) = mismatches(text)
    assert warning.code == "touching-not-adjacent"
    assert warning.location.line == 13 and warning.location.field == "adjacency.B"
    assert "the polygons of B and C share a border (length 1)" in warning.message
    assert "add C to adjacency.B and B to adjacency.C" in warning.fix


def test_the_hub_is_everything_else_when_all_other_regions_are_drawn() -> None:
    text = MAP.replace("  H: [A, B, C, D]\n", "  H: [A, B, C]\n").replace("  D: [H]\n", "  D: []\n")
    (warning,) = mismatches(text)
    assert warning.code == "touching-not-adjacent"
    assert "the polygons of H and D share a border" in warning.message


def test_an_undrawn_region_leaves_the_hub_out_but_drawn_pairs_are_still_compared() -> None:
    text = MAP.replace("  D: {polygon: [[1, 2], [2, 2], [2, 3], [1, 3]]}\n", "  D: {}\n")
    text = text.replace("  H: [A, B, C, D]\n", "  H: [D]\n").replace("  A: [H, B]\n", "  A: [B]\n")
    text = text.replace("  B: [H, A, C]\n", "  B: [A]\n").replace("  C: [H, B]\n", "  C: []\n")
    (warning,) = mismatches(text)  # not H's missing borders: its area is unknown
    assert "the polygons of B and C share a border" in warning.message


def test_corners_and_gaps_within_the_tolerance_are_not_judged() -> None:
    corner = MAP.replace(
        "  D: {polygon: [[1, 2], [2, 2], [2, 3], [1, 3]]}",
        "  D: {polygon: [[3, 1], [4, 1], [4, 2], [3, 2]]}",  # touches C at one corner
    )
    assert mismatches(corner) == []  # D not listed with C: fine
    listed = corner.replace("  C: [H, B]\n", "  C: [H, B, D]\n").replace(
        "  D: [H]\n", "  D: [H, C]\n"
    )
    assert mismatches(listed) == []  # listed: fine too
    # C drawn 1e-9 to the right of B: a rounding gap, within the tolerance (3e-6)
    gap = MAP.replace(
        "[[2, 0], [3, 0], [3, 1], [2, 1]]", "[[2.000000001, 0], [3, 0], [3, 1], [2.000000001, 1]]"
    )
    assert mismatches(gap) == []


def test_only_explicit_maps_are_compared() -> None:
    star = MAP.split("adjacency:\n")[0] + "adjacency: star\n" + MAP.split("  D: [H]\n")[1]
    playbook = parse_playbook(star, "map.yaml")
    assert playbook.adjacency_mode == "star"
    assert [w for w in playbook.warnings if w.code in CODES] == []
