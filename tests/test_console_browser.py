"""End to end in a real headless browser (Playwright with Debian's Chromium).

The console serves the embedded console fleet (three times faster than real time) on
a free loopback port; the browser signs in, calls plays, injects a fault, and reads
what the page shows. The team of examples/isr/team.yaml (five times faster) shows its
constraints in the Team panel: who holds R_CS, the coverage of R_BC, and the team alert
and safe fallback when a UAV is lost at the station. Screenshots go to
test-artifacts/console/.

Skipped, with the reason, when Playwright or /usr/bin/chromium is missing (CI installs
the Debian package ``chromium``); browsers are never downloaded.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from playcall.console.app import Console
from playcall.console.backend import EmbeddedBackend
from playcall.console.server import ConsoleServer
from playcall.fleet.loader import load_fleet
from playcall.fleet.missionlog import read_records
from playcall.fleet.teamfeed import TeamStatusFeed
from playcall.fleet.teamrun import STATUS_STALE_S
from playcall.playbook import load_playbook
from tests.test_console_helpers import ARTIFACTS, KEY, UNREALIZABLE, WAIT, start
from tests.test_team_runtime import team_fleet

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


# --- the Team panel (examples/isr/team.yaml) --------------------------------------------

TEAM_SCALE = 5.0


@pytest.fixture
def team_served(tmp_path: Path) -> Iterator[tuple[EmbeddedBackend, str]]:
    """The ISR team (one-at-cs, bc-watched) embedded, five times faster than real time,
    with a slow refuel: a UAV low on fuel holds R_CS for about 9 s of wall time."""
    fleet = load_fleet(team_fleet(tmp_path, refuel_rate=2.0))
    backend = EmbeddedBackend(fleet, log_path=tmp_path / "team.db", time_scale=TEAM_SCALE)
    backend.start()
    try:
        assert backend.wait_ready(WAIT)
        console = Console(backend, allowed_hosts=["127.0.0.1"])
        with ConsoleServer(console.app, "127.0.0.1", 0) as server:
            yield backend, server.url
    finally:
        backend.close()


@pytest.fixture
def team_tab(browser: Any, team_served: tuple[EmbeddedBackend, str]) -> Iterator[Page]:
    page = Page(browser, team_served[1])
    try:
        yield page
    finally:
        page.close()


def test_the_team_panel_shows_each_constraint_and_follows_the_team(team_tab: Page) -> None:
    page = team_tab.page
    expect(page.locator("#constraints-panel")).to_be_visible()
    expect(page.locator("#constraints-step")).to_contain_text("joint step")
    at_cs = page.get_by_test_id("constraint-one-at-cs")
    holder = at_cs.locator(".holder")
    cover = page.get_by_test_id("coverage-bc-watched")
    expect(holder).to_have_text("R_CS: free")
    expect(cover).to_have_text("R_BC: TrackTargetBC not called")
    expect(cover).to_have_class("indicator not-called")
    expect(page.get_by_test_id("constraint-refuel-to-full")).to_contain_text("guaranteed")
    expect(page.get_by_test_id("constraint-refuelling-ends")).to_contain_text("assumed")
    expect(page.get_by_test_id("team-source")).to_be_hidden()  # the coordinator runs here
    team_tab.sign_in("operator", "tess")
    # the team call: R_BC is reached, then covered by a UAV of bc-team
    page.get_by_test_id("team-bc-team-TrackTargetBC").click()
    expect(page.get_by_test_id("toast").last).to_contain_text("TrackTargetBC → team bc-team")
    expect(cover).to_have_class("indicator covered")
    expect(cover).to_have_text(re.compile(r"^R_BC covered by uav-[12](, uav-[12])?$"))
    # a fault sends uav-3 to refuel: it holds the station
    page.get_by_test_id("fault-uav-3-Fuel").click()
    expect(holder).to_have_text("R_CS: uav-3")
    expect(holder).to_have_class("holder held")
    expect(team_tab.card("uav-3", "region")).to_contain_text("R_CS")
    expect(cover).to_have_class("indicator covered")  # R_BC stays covered meanwhile
    expect(page.locator("#team-fallback")).to_be_hidden()
    team_tab.screenshot("team-panel.png")


def test_a_vehicle_lost_at_the_station_raises_a_team_alert(
    team_tab: Page, team_served: tuple[EmbeddedBackend, str]
) -> None:
    page = team_tab.page
    backend = team_served[0]
    team_tab.sign_in("operator", "tess")
    holder = page.get_by_test_id("constraint-one-at-cs").locator(".holder")
    page.get_by_test_id("fault-uav-3-Fuel").click()
    expect(holder).to_have_text("R_CS: uav-3")
    backend.runner.kill("uav-3")  # a crash: it leaves the bus without a word
    lost = page.locator("#alerts li[data-kind=team-lost]")
    expect(lost).to_have_count(1)
    expect(lost).to_have_class("danger")
    expect(lost).to_contain_text("uav-3 lost while holding R_CS (one-at-cs)")
    expect(lost).to_contain_text("Safe fallback: R_CS stay reserved for uav-3")
    banner = page.locator("#team-fallback")
    expect(banner).to_be_visible()
    expect(banner).to_have_text("SAFE FALLBACK: uav-3 lost, R_CS reserved")
    expect(holder).to_have_text("R_CS: free · reserved for uav-3 (lost)")
    expect(page.locator("#alerts")).to_contain_text("uav-3 lost: its link is down")
    team_tab.screenshot("team-lost.png")
    # back (at its start): the reservation is lifted, it is directed again
    backend.runner.restart("uav-3")
    found = page.locator("#alerts li[data-kind=team-found]")
    expect(found).to_contain_text("uav-3 is back")
    expect(found).to_contain_text("the safe fallback is over")
    expect(banner).to_be_hidden()
    expect(holder).not_to_contain_text("reserved")


def test_the_team_panel_of_a_joined_console_shows_the_published_status(
    browser: Any, tmp_path: Path
) -> None:
    """A console that does not run the coordinator (as with --zenoh --connect) shows the
    status it hears on the bus: here a TeamStatusFeed on another station of the embedded
    network, its clock in the test's hands (to make the picture stale)."""
    fleet = load_fleet(team_fleet(tmp_path, refuel_rate=2.0))
    backend = EmbeddedBackend(fleet, log_path=tmp_path / "team.db", time_scale=TEAM_SCALE)
    now = [0.0]
    bus = backend.runner.network.bus()
    feed = TeamStatusFeed(fleet, bus, backend.monitor, key=backend.key, clock=lambda: now[0])
    backend.team = feed
    backend.start()
    tab: Page | None = None
    try:
        assert backend.wait_ready(WAIT)
        console = Console(backend, allowed_hosts=["127.0.0.1"])
        with ConsoleServer(console.app, "127.0.0.1", 0) as server:
            tab = Page(browser, server.url)
            page = tab.page
            source = page.get_by_test_id("team-source")
            expect(source).to_contain_text("waiting for the team coordinator's status")
            expect(page.locator("#constraints-step")).to_have_text("no status yet")
            at_cs = page.get_by_test_id("constraint-one-at-cs")
            expect(at_cs).to_contain_text("no status yet")
            feed.start()  # the coordinator's statuses arrive
            expect(source).to_have_text(
                "status published by the team coordinator of the fleet (on the bus)"
            )
            expect(page.locator("#constraints-step")).to_contain_text("joint step")
            expect(at_cs.locator(".holder")).to_have_text("R_CS: free")
            tab.sign_in("operator", "tess")
            page.get_by_test_id("fault-uav-3-Fuel").click()
            expect(at_cs.locator(".holder")).to_have_text("R_CS: uav-3")
            # the coordinator falls silent: the panel says its picture may be old
            assert backend.runner.team is not None
            backend.runner.team.close()
            now[0] += STATUS_STALE_S + 1
            expect(source).to_contain_text("the team coordinator is silent")
            expect(source).to_have_class("team-source hint stale")
            expect(at_cs.locator(".holder")).to_have_text("R_CS: uav-3")
    finally:
        if tab is not None:
            tab.close()
        feed.close()
        backend.close()


# --- the Team panel in contracts mode (examples/isr/team-contracts.yaml) -----------------

CONTRACTS = Path(__file__).resolve().parent.parent / "examples" / "isr" / "team-contracts.yaml"
CONTRACTS_SCALE = 2.0


@pytest.fixture
def contracts_served(tmp_path: Path) -> Iterator[tuple[EmbeddedBackend, str]]:
    """Three UAVs sharing R_CS in contracts mode (each its own contract controller, the
    token passed on the bus), twice as fast as real time, with a slow refuel: a UAV low
    on fuel holds R_CS for the agents' longest hold, 5 mission seconds (2.5 s here)."""
    path = team_fleet(tmp_path, refuel_rate=2.0, source=CONTRACTS)
    backend = EmbeddedBackend(
        load_fleet(path),
        log_path=tmp_path / "contracts.db",
        time_scale=CONTRACTS_SCALE,
        team_mode="contracts",
    )
    backend.start()
    try:
        assert backend.wait_ready(WAIT)
        console = Console(backend, allowed_hosts=["127.0.0.1"])
        with ConsoleServer(console.app, "127.0.0.1", 0) as server:
            yield backend, server.url
    finally:
        backend.close()


def test_the_team_panel_in_contracts_mode(
    browser: Any, contracts_served: tuple[EmbeddedBackend, str]
) -> None:
    backend, url = contracts_served
    tab = Page(browser, url)
    try:
        page = tab.page
        expect(page.locator("#constraints-panel")).to_be_visible()
        expect(page.locator("#constraints-step")).to_contain_text("contracts")
        holder = page.get_by_test_id("constraint-one-at-cs").locator(".holder")
        tab.sign_in("operator", "tess")
        # a fault sends uav-3 to refuel: it takes the token and holds the station
        page.get_by_test_id("fault-uav-3-Fuel").click()
        expect(holder).to_have_text(re.compile(r"^R_CS: uav-3"))
        backend.runner.kill("uav-3")  # a crash while it holds the token
        lost = page.locator("#alerts li[data-kind=team-lost]")
        expect(lost).to_have_count(1)
        expect(lost).to_have_class("danger")
        expect(lost).to_contain_text("uav-3 lost while holding the token of R_CS")
        banner = page.locator("#team-fallback")
        expect(banner).to_have_text("SAFE FALLBACK: uav-3 lost, R_CS reserved")
        expect(holder).to_contain_text("reserved for uav-3 (lost)")
        tab.screenshot("team-contracts-lost.png")
    finally:
        tab.close()
