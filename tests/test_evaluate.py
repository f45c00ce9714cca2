"""Uncertain classifiers and ``playcall evaluate`` (docs/evaluate.md).

Seeded, bounded runs in the real continuous simulator with the real synthesized
controllers: ``confirm: 2`` removes most wrong TrackTarget switches at a 5 % false-positive
rate and costs about one sample of latency; the control without confirm does switch
wrongly, so the result is not vacuous. Classifier files are validated like playbooks
(exit 2 naming file, line and field).
"""

from __future__ import annotations

import contextlib
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from playcall.cli import main
from playcall.errors import InputError
from playcall.evaluate.run import (
    default_classifier,
    run_missions,
    summarize,
    with_confirm,
)
from playcall.evaluate.stats import mean_interval, share_interval
from playcall.pipeline import synthesized_controller
from playcall.playbook import load_playbook
from playcall.sim.classifier import Classifier, ClassifierModel, SensorError, parse_classifier
from playcall.sim.discrete import simulate
from playcall.sim.scenario import parse_scenario
from playcall.spec.compiler import compile_playbook

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
PLAYCALL = Path(sys.executable).with_name("playcall")


@pytest.fixture(scope="module")
def trade_off() -> dict[str, object]:
    playbook = load_playbook(ISR)
    classifier = default_classifier(playbook, ["TrackTargetBC"], 0.05)
    out: dict[str, object] = {}
    for label, k in (("plain", None), ("confirm", 2)):
        variant = with_confirm(playbook, k)
        controller = synthesized_controller(compile_playbook(variant))
        out[label] = run_missions(
            variant,
            controller,
            classifier,
            runs=24,
            seed=3,
            duration=60.0,
            plays=["TrackTargetBC"],
        )
    return out


def test_confirm_2_removes_most_wrong_track_target_switches(trade_off: dict[str, object]) -> None:
    plain, confirmed = trade_off["plain"], trade_off["confirm"]
    assert isinstance(plain, tuple) and isinstance(confirmed, tuple)
    control = sum(r.false_alarms for r in plain)
    kept = sum(r.false_alarms for r in confirmed)
    assert control >= 24  # the control switches wrongly: the comparison is not vacuous
    assert kept * 4 <= control
    assert all(r.false_alarms == r.wrong_switches for r in plain)  # only Target errs
    assert not any(r.fallbacks or r.violations or r.dry for r in (*plain, *confirmed))


def test_confirm_2_costs_about_one_sample_of_latency(trade_off: dict[str, object]) -> None:
    plain, confirmed = trade_off["plain"], trade_off["confirm"]
    assert isinstance(plain, tuple) and isinstance(confirmed, tuple)
    first = [summarize(runs).of("first_correct") for runs in (plain, confirmed)]
    assert first[0].n == first[1].n == 24
    assert first[0].mean is not None and first[1].mean is not None
    assert 0.5 <= first[1].mean - first[0].mean <= 1.5  # one sample is 1 s
    assert all(r.success for r in (*plain, *confirmed))


def test_runs_are_reproduced_by_their_seed() -> None:
    playbook = load_playbook(ISR)
    controller = synthesized_controller(compile_playbook(playbook))
    classifier = default_classifier(playbook, ["TrackTargetBC"], 0.1)

    def fly(seed: int) -> list[dict[str, object]]:
        runs = run_missions(
            playbook,
            controller,
            classifier,
            runs=3,
            seed=seed,
            duration=30.0,
            plays=["TrackTargetBC"],
        )
        return [r.to_json() for r in runs]

    assert fly(5) == fly(5)
    assert fly(5) != fly(6)


def test_a_classifier_errs_at_its_rates_with_its_latency_and_flicker() -> None:
    model = ClassifierModel(
        (
            ("A", SensorError(false_positive=0.1)),
            ("B", SensorError(latency=3)),
            ("C", SensorError(false_negative=0.05, flicker=4.0)),
        )
    )
    classifier = Classifier(model, seed=1)
    truth = [t >= 50 for t in range(20_000)]
    read = [classifier.sample({"A": False, "B": t, "C": True}) for t in truth]
    share = sum(r["A"] for r in read) / len(read)
    assert abs(share - 0.1) < 0.01
    assert [r["B"] for r in read[:60]] == [t >= 53 for t in range(60)]
    runs, current = [], 0
    for r in read:
        if not r["C"]:
            current += 1
        elif current:
            runs.append(current)
            current = 0
    assert abs(sum(runs) / len(runs) - 4.0) < 0.5
    # one sensor's errors do not change another's draws
    alone = Classifier(ClassifierModel((("A", SensorError(false_positive=0.1)),)), seed=1)
    assert [alone.sample({"A": False})["A"] for _ in range(500)] == [r["A"] for r in read[:500]]


def test_the_intervals_are_the_textbook_ones() -> None:
    e = mean_interval([1.0, 2.0, 3.0, 4.0])
    assert e.mean == 2.5 and e.low is not None and e.high is not None
    assert math.isclose(e.high - e.mean, 1.959963984540054 * math.sqrt(5 / 3 / 4))
    w = share_interval(0, 20)
    assert w.mean == 0 and w.low == 0 and w.high is not None and 0.15 < w.high < 0.17
    assert share_interval(10, 10).high == 1.0


BAD_FILES = [
    ("sensors:\n  Target: {false_positive: 1.5}\n", 2, "sensors.Target.false_positive", "0 to 1"),
    ("sensors:\n  Target: {latency: -1}\n", 2, "sensors.Target.latency", "from 0"),
    ("sensors:\n  Target: {latency: 0.5}\n", 2, "sensors.Target.latency", "whole number"),
    ("sensors:\n  Target: {flicker: 0.5}\n", 2, "sensors.Target.flicker", "at least 1"),
    ("sensors:\n  Target: {false_postive: 0.1}\n", 2, "sensors.Target.false_postive", "did you"),
    ("sensors:\n  Targt: {false_positive: 0.1}\n", 2, "sensors.Targt", "'Target'"),
    ("period: 0\nsensors: {}\n", 1, "period", "positive"),
    ("sensors: [Target]\n", 1, "sensors", "mapping"),
]


@pytest.mark.parametrize(("text", "line", "field", "words"), BAD_FILES)
def test_a_bad_classifier_file_names_line_and_field(
    text: str, line: int, field: str, words: str
) -> None:
    with pytest.raises(InputError) as caught:
        parse_classifier(text, "camera.yaml", sensors=("Target", "DataOut", "Fuel", "Sensor"))
    [problem] = caught.value.diagnostics
    assert (problem.location.file, problem.location.line) == ("camera.yaml", line)
    assert problem.location.field == field
    assert words in problem.message + problem.fix


def test_evaluate_exits_2_on_a_bad_classifier_file(tmp_path: Path) -> None:
    camera = tmp_path / "camera.yaml"
    camera.write_text("classifier: cam\nsensors:\n  Target: {false_positive: 2}\n", "utf-8")
    done = subprocess.run(
        [str(PLAYCALL), "evaluate", str(ISR), "--runs", "2", "--classifier", str(camera)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 2
    assert f"{camera}:3:" in done.stderr and "sensors.Target.false_positive" in done.stderr
    assert "Traceback" not in done.stderr


def test_evaluate_writes_the_document_and_the_plot(tmp_path: Path) -> None:
    camera = tmp_path / "camera.yaml"
    camera.write_text(
        "classifier: camera\nperiod: 1.0\nsensors:\n"
        "  Target: {false_positive: 0.1, false_negative: 0.02, latency: 1}\n",
        "utf-8",
    )
    args = [
        "evaluate",
        str(ISR),
        "--runs",
        "3",
        "--duration",
        "40",
        "--seed",
        "2",
        "--play",
        "TrackTargetBC",
        "--classifier",
        str(camera),
        "--rates",
        "0,0.1",
        "-o",
        str(tmp_path / "out.json"),
        "--plot",
        str(tmp_path / "sweep.png"),
    ]
    with contextlib.chdir(tmp_path):
        result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    assert "time to first correct behavior" in result.stdout and "confirm: 2" in result.stdout
    document = json.loads((tmp_path / "out.json").read_text("utf-8"))
    assert [v["label"] for v in document["variants"]] == ["no confirm (as written)", "confirm: 2"]
    assert {row["rate"] for row in document["sweep"]} == {0.0, 0.1}
    assert document["classifier"]["sensors"]["Target"]["latency"] == 1
    for variant in document["variants"]:
        assert len(variant["runs"]) == 3
        assert set(variant["summary"]) >= {"first_correct", "wrong_time", "success"}
    assert (tmp_path / "sweep.png").stat().st_size > 10_000


def test_a_scenario_reads_its_sensors_through_its_classifier(tmp_path: Path) -> None:
    (tmp_path / "camera.yaml").write_text("sensors:\n  Target: {false_positive: 0.3}\n", "utf-8")
    playbook = load_playbook(ISR)
    controller = synthesized_controller(compile_playbook(playbook))
    sensors = playbook.sensor_names
    text = (
        "steps: 30\nclassifier: camera.yaml\nseed: {seed}\n"
        "events:\n  - {{at: 0, call: TrackTargetBC}}\n"
    )
    source = str(tmp_path / "s.yaml")

    def tracked(seed: int) -> list[int]:
        scenario = parse_scenario(text.format(seed=seed), source, sensors=sensors)
        trace, _ = simulate(controller, scenario)
        return [s.step for s in trace.steps if "TrackTarget" in s.behaviors]

    assert tracked(1) == tracked(1) and tracked(1)  # no target, yet false alarms
    assert tracked(1) != tracked(2)
    clean = parse_scenario(text.replace("classifier: camera.yaml\n", "").format(seed=1), source)
    trace, _ = simulate(controller, clean)
    assert not any("TrackTarget" in s.behaviors for s in trace.steps)
    with pytest.raises(InputError) as caught:
        parse_scenario(text.replace("camera.yaml", "nikon.yaml").format(seed=1), source)
    [problem] = caught.value.diagnostics
    assert (problem.location.line, problem.location.field) == (2, "classifier")
