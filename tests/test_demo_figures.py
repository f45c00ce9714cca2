"""The paper's story for Figures 2-5, asserted on the synthesized ISR controller."""

from __future__ import annotations

from functools import cache

from playcall.controller.model import Controller
from playcall.pipeline import load_spec, synthesize
from playcall.sim.discrete import simulate
from playcall.sim.scenario import load_scenario
from playcall.sim.trace import Trace

from .conftest import ISR, SCENARIOS


@cache
def isr_controller() -> Controller:
    loaded = load_spec(ISR)
    result = synthesize(loaded.spec, explicit=True)
    assert result.realizable and result.explicit is not None
    return result.explicit


def run(name: str) -> Trace:
    controller = isr_controller()
    commands = tuple(v.name for v in controller.spec.variables if v.role == "command")
    scenario = load_scenario(SCENARIOS / f"{name}.yaml", commands=commands)
    trace, initial = simulate(controller, scenario)
    assert initial.region == "R_o" and initial.behaviors == ()
    assert all(not step.events for step in trace.steps), "no assumption may be violated"
    return trace


def test_fig2_shortest_way_to_bc_then_search_forever() -> None:
    trace = run("fig2-track-no-target")
    # R_o is adjacent to R_BC: the shortest way is one step
    assert trace.steps[0].region == "R_BC"
    for step in trace.steps:
        assert step.region == "R_BC"
        assert step.behaviors == ("SearchArea",)


def test_fig3_track_target_the_step_it_appears() -> None:
    trace = run("fig3-track-target-found")
    target_at = 5
    for step in trace.steps[:target_at]:
        assert step.region == "R_BC" and step.behaviors == ("SearchArea",)
    for step in trace.steps[target_at:]:
        assert step.region == "R_BC" and step.behaviors == ("TrackTarget",)


def test_fig4_refuel_at_control_station_then_back_to_search() -> None:
    trace = run("fig4-track-then-refuel")
    steps = trace.steps
    assert steps[4].behaviors == ("TrackTarget",)
    fuel_fails, fuel_back = 7, 14
    # TrackTarget stops the step fuel fails; fly R_BC -> R_o -> R_CS by the shortest way
    assert "TrackTarget" not in steps[fuel_fails].behaviors
    assert [s.region for s in steps[fuel_fails : fuel_fails + 2]] == ["R_o", "R_CS"]
    assert steps[fuel_fails + 1].behaviors == ("Refuel",)
    for step in steps[fuel_fails + 1 : fuel_back]:
        assert step.region == "R_CS" and step.behaviors == ("Refuel",)
    # fuel back: straight back to R_BC and SearchArea (the target was lost at step 10)
    assert [s.region for s in steps[fuel_back : fuel_back + 2]] == ["R_o", "R_BC"]
    for step in steps[fuel_back + 1 :]:
        assert step.region == "R_BC" and step.behaviors == ("SearchArea",)
    assert trace.regions_visited == ("R_BC", "R_o", "R_CS", "R_o", "R_BC")


def test_fig5_forest_search_delivery_and_perimeter() -> None:
    trace = run("fig5-forest-plays")
    steps = trace.steps
    assert steps[0].region == "R_F" and steps[0].behaviors == ("SearchArea",)
    data_out, data_done, perimeter = 4, 9, 12
    for step in steps[:data_out]:
        assert step.region == "R_F" and step.behaviors == ("SearchArea",)
    # DataOut: fly R_F -> R_o -> R_CS and DeliverData there
    assert [s.region for s in steps[data_out : data_out + 2]] == ["R_o", "R_CS"]
    for step in steps[data_out + 1 : data_done]:
        assert step.region == "R_CS" and step.behaviors == ("DeliverData",)
    # storage free again: back to the forest, SearchArea
    assert [s.region for s in steps[data_done : data_done + 2]] == ["R_o", "R_F"]
    assert steps[data_done + 1].behaviors == ("SearchArea",)
    # SearchForestPerimeter called: SearchPerimeter in R_F
    for step in steps[perimeter:]:
        assert step.play == "SearchForestPerimeter"
        assert step.region == "R_F" and step.behaviors == ("SearchPerimeter",)
