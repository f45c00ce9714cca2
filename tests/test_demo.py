"""`playcall demo` writes every file of the demonstration, with real pictures."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.image
import numpy as np
from click.testing import CliRunner

from playcall.cli import main


def test_demo_writes_everything(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    result = CliRunner().invoke(main, ["demo", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "realizable: yes" in result.output and "verified" in result.output
    for name in (
        "spec.txt",
        "spec.tex",
        "spec.json",
        "controller.json",
        "controller.dot",
        "report.md",
    ):
        assert (out / name).stat().st_size > 100, name
    figures = sorted((out / "figures").glob("*.png"))
    assert len(figures) == 8  # timeline + map for each of the four figures
    for png in figures:
        image = matplotlib.image.imread(png)
        height, width = image.shape[:2]
        assert height > 300 and width > 500
        pixels = image.reshape(-1, image.shape[-1])
        colours = np.unique((pixels * 255).astype(np.uint8), axis=0)
        assert len(colours) > 20, png.name
        # not mostly one colour
        _, counts = np.unique((pixels * 255).astype(np.uint8), axis=0, return_counts=True)
        assert counts.max() < 0.9 * len(pixels), png.name
    traces = sorted((out / "traces").glob("*.json"))
    assert [t.stem for t in traces] == [
        "fig2-track-no-target",
        "fig3-track-target-found",
        "fig4-track-then-refuel",
        "fig5-forest-plays",
    ]
    fig4 = json.loads(traces[2].read_text())
    assert {"step", "play", "sensors", "region", "behaviors", "state"} <= set(fig4[0])
    report = (out / "report.md").read_text()
    assert (
        "![fig4-track-then-refuel-timeline](figures/fig4-track-then-refuel-timeline.png)" in report
    )
    controller = json.loads((out / "controller.json").read_text())
    assert controller["format"] == "playcall-controller" and controller["version"] == 2
    assert controller["symbolic"]["moves"] and controller["explicit"]["states"]
