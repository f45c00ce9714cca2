"""End to end in a real headless browser (Playwright with Debian's Chromium).

The console serves the embedded console fleet (three times faster than real time) on
a free loopback port; the browser signs in, calls plays, injects a fault, and reads
what the page shows. Screenshots of both views go to test-artifacts/console/.

Skipped, with the reason, when Playwright or /usr/bin/chromium is missing (CI installs
the Debian package ``chromium``); browsers are never downloaded.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from playcall.console.app import Console
from playcall.console.backend import EmbeddedBackend
from playcall.console.server import ConsoleServer
from playcall.fleet.missionlog import read_records
from playcall.playbook import load_playbook
from tests.test_console_helpers import ARTIFACTS, KEY, UNREALIZABLE, start

CHROMIUM = os.environ.get("PLAYCALL_CHROMIUM", "/usr/bin/chromium")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
TIMEOUT_MS = 20_000

if not Path(CHROMIUM).exists():
    pytest.skip(
        f"no Chromium at {CHROMIUM}: install Debian's package `chromium` (apt-get install -y "
        "chromium) to run the browser tests",
        allow_module_level=True,
    )
sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright is not installed")
expect = sync_api.expect
expect.set_options(timeout=TIMEOUT_MS)


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS, timeout=30_000)
        try:
            yield browser
        finally:
            browser.close()


@pytest.fixture
def served(tmp_path: Path) -> Iterator[tuple[EmbeddedBackend, Console, str]]:
    backend, console = start(
        tmp_path, design=[load_playbook(UNREALIZABLE)], allowed_hosts=["127.0.0.1"]
    )
    try:
        with ConsoleServer(console.app, "127.0.0.1", 0) as server:
            yield backend, console, server.url
    finally:
        backend.close()


class Page:
    """A browser tab on the console that fails the test on any script error."""

    def __init__(self, browser: Any, url: str) -> None:
        self.context = browser.new_context(viewport={"width": 1500, "height": 1000})
        self.context.set_default_timeout(TIMEOUT_MS)
        self.page = self.context.new_page()
        self.errors: list[str] = []
        self.page.on("pageerror", lambda error: self.errors.append(str(error)))
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.goto(url + "/")
        self.page.wait_for_selector("body[data-ready=true]")
        expect(self.page.locator("#status-line")).to_contain_text("live")

    def sign_in(self, role: str, name: str) -> None:
        page = self.page
        page.fill("#login-name", name)
        if role == "operator":
            page.fill("#login-key", KEY)
            page.click("#login-operator")
        else:
            page.click("#login-observer")
        expect(page.locator("#session-role")).to_have_text(role)
        expect(page.locator("#session-name")).to_have_text(name)

    def card(self, vehicle: str, part: str) -> Any:
        return self.page.get_by_test_id(f"{part}-{vehicle}")

    def screenshot(self, name: str) -> Path:
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        path = ARTIFACTS / name
        self.page.evaluate("window.scrollTo(0, 0)")
        self.page.wait_for_timeout(600)  # the timelines redraw at most five times a second
        self.page.screenshot(path=str(path), full_page=True)
        assert path.stat().st_size > 10_000
        return path

    def close(self) -> None:
        self.context.close()
        assert self.errors == [], self.errors


@pytest.fixture
def tab(browser: Any, served: tuple[EmbeddedBackend, Console, str]) -> Iterator[Page]:
    page = Page(browser, served[2])
    try:
        yield page
    finally:
        page.close()


def test_operator_calls_a_play_and_watches_it(
    tab: Page, served: tuple[EmbeddedBackend, Console, str]
) -> None:
    page = tab.page
    tab.sign_in("operator", "alice")
    button = page.get_by_test_id("call-uav-1-TrackTargetBC")
    expect(button).to_be_enabled()
    button.click()
    expect(page.get_by_test_id("toast").last).to_contain_text("TrackTargetBC → uav-1")
    expect(tab.card("uav-1", "play")).to_contain_text("TrackTargetBC")
    expect(tab.card("uav-1", "region")).to_contain_text("R_BC")
    expect(tab.card("uav-1", "behaviors")).to_contain_text("SearchArea")
    expect(page.get_by_test_id("call-uav-1-TrackTargetBC")).to_have_class("play-button active")
    # the map shows uav-1 in R_BC, which is highlighted; the timeline has its lanes
    expect(page.locator("#map g.vehicle[data-vehicle=uav-1]")).to_have_attribute(
        "data-region", "R_BC"
    )
    expect(page.locator("#region-isr-demo-R_BC")).to_have_class("region plain occupied")
    expect(page.get_by_test_id("timeline-uav-1")).to_contain_text("TrackTargetBC")
    expect(page.get_by_test_id("activity").first).to_contain_text(
        "alice (operator) called TrackTargetBC on uav-1"
    )
    # the fleet file's script is not played unless asked: uav-3 has no play
    expect(tab.card("uav-3", "play")).to_contain_text("no play")
    tab.screenshot("mission-operator.png")
    backend = served[0]
    assert backend.log is not None
    sent = [r.data for r in read_records([backend.log.path]) if r.kind == "call-sent"]
    assert [s["console"]["user"] for s in sent] == ["alice"]
    assert sent[0]["console"]["remote"] == "127.0.0.1"


def test_a_fuel_failure_shows_refuel_and_the_alert(tab: Page) -> None:
    page = tab.page
    tab.sign_in("operator", "trainer")
    page.get_by_test_id("call-uav-1-TrackTargetBC").click()
    expect(tab.card("uav-1", "behaviors")).to_contain_text("SearchArea")
    fault = page.get_by_test_id("fault-uav-1-Fuel")
    expect(fault).to_have_text("Fail Fuel")
    fault.click()
    expect(tab.card("uav-1", "behaviors")).to_contain_text("Refuel")
    expect(tab.card("uav-1", "contingency")).to_contain_text("contingency refuel")
    expect(tab.card("uav-1", "health")).to_contain_text("Fuel FAILED")
    alerts = page.locator("#alerts")
    expect(alerts).to_contain_text("uav-1: health sensor Fuel failed")
    expect(alerts).to_contain_text("contingency refuel takes over instead of TrackTargetBC")
    expect(page.locator("#alerts li.danger").first).to_be_visible()
    tab.screenshot("mission-refuel.png")
    # the vehicle refuels in R_CS and returns to its play
    expect(tab.card("uav-1", "health")).not_to_contain_text("FAILED")
    expect(tab.card("uav-1", "region")).to_contain_text("R_BC")
    expect(alerts).to_contain_text("contingency refuel is over; back to TrackTargetBC")


def test_an_observer_can_call_nothing(
    tab: Page, served: tuple[EmbeddedBackend, Console, str]
) -> None:
    page = tab.page
    tab.sign_in("observer", "olga")
    for testid in ("call-uav-1-TrackTargetBC", "fault-uav-1-Fuel", "team-bc-team-TrackTargetBC"):
        expect(page.get_by_test_id(testid)).to_be_disabled()
    expect(page.locator(".observer-note").first).to_contain_text("Sign in as an operator")
    # the API refuses the call even when the page is bypassed
    status = page.evaluate(
        """async () => (await fetch('/api/vehicles/uav-1/call', {method: 'POST',
            headers: {'Content-Type': 'application/json'},
            body: JSON.stringify({play: 'TrackTargetBC'})})).status"""
    )
    assert status == 403
    page.evaluate("window.playcallConsole.callPlay({vehicle: 'uav-1'}, 'TrackTargetBC')")
    toast = page.get_by_test_id("toast").last
    expect(toast).to_contain_text("refused (403)")
    expect(toast).to_contain_text("observer")
    expect(tab.card("uav-1", "play")).to_contain_text("no play")
    tab.screenshot("mission-observer.png")
    refused = [e for e in tab.errors if "status of 403" in e]
    assert len(refused) == 2  # the browser reports the two refused requests
    tab.errors = [e for e in tab.errors if e not in refused]
    backend = served[0]
    assert backend.log is not None
    assert not [r for r in read_records([backend.log.path]) if r.kind == "call-sent"]
    # not signed in at all: the same buttons are disabled
    page.click("#logout")
    expect(page.locator("#login-form")).to_be_visible()
    expect(page.get_by_test_id("call-uav-2-SearchForest")).to_be_disabled()


def test_design_view(tab: Page) -> None:
    page = tab.page
    page.click("#tab-design")
    expect(page.get_by_test_id("verdict")).to_have_text("REALIZABLE")
    plays = page.get_by_test_id("plays-table")
    headers = plays.locator("th").all_inner_texts()
    assert headers == [
        "Command",
        "Behavior 1",
        "Region 1",
        "Mission Sensor",
        "Behavior 2",
        "Region 2",
        "Health Sensors",
    ]
    expect(plays.locator("tbody tr").first).to_contain_text("TrackTargetBC")
    contingencies = page.get_by_test_id("contingencies-table")
    assert contingencies.locator("th").all_inner_texts()[1:] == [
        "Health False",
        "Health True",
        "Contingency Behavior",
        "Region",
    ]
    expect(contingencies).to_contain_text("Refuel")
    expect(page.get_by_test_id("spec")).to_contain_text("System liveness")
    expect(page.get_by_test_id("spec")).to_contain_text("template (4)")
    tab.screenshot("design.png")
    page.get_by_test_id("playbook-far-mission-sensor").click()
    expect(page.get_by_test_id("verdict")).to_have_text("UNREALIZABLE")
    explanation = page.get_by_test_id("explanation")
    expect(explanation).to_contain_text("Why it is unrealizable")
    expect(explanation).to_contain_text("Counter-play")
    expect(page.get_by_test_id("counterplay-table").locator("tbody tr").first).to_be_visible()
    expect(explanation).to_contain_text("fix:")
    tab.screenshot("design-unrealizable.png")
    # a draft pasted in the browser
    page.click("#draft summary")
    page.fill(
        "#draft-text",
        UNREALIZABLE.read_text(encoding="utf-8").replace("region_1: A", "region_1: Q"),
    )
    page.click("#draft-check")
    expect(page.locator(".diag").first).to_contain_text("Q")
    assert [e for e in tab.errors if "status of 400" in e]  # the draft was refused
    tab.errors = [e for e in tab.errors if "status of 400" not in e]
    page.click("#tab-mission")
    expect(page.locator("#view-mission")).to_be_visible()
