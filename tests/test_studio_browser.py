"""The design studio in a real browser: `robustarm studio` served, driven by Playwright on Debian's Chromium.

Skipped, saying what is missing, without a Chromium executable or the playwright package (CI installs both:
.ci/run and the ``test`` extra).
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import struct
import tomllib

import pytest
from conftest import EXACT, SCENARIOS, StudioProcess, alive, children_of

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or (
    "/usr/bin/chromium" if os.access("/usr/bin/chromium", os.X_OK) else None)
try:
    from playwright.sync_api import expect, sync_playwright
except ImportError:
    sync_playwright = None
_missing = ([] if CHROMIUM else ["no Chromium executable (chromium or chromium-browser on PATH, or "
                                 "/usr/bin/chromium; Debian: apt-get install chromium)"]) + (
    [] if sync_playwright else ["the playwright package is not importable (pip install -e '.[test]')"])
if _missing:
    pytest.skip("browser tests of the studio skipped: " + "; ".join(_missing), allow_module_level=True)

import numpy as np  # noqa: E402

from robustarm import design_joint, design_pole_clustering, load_scenario, parse_scenario  # noqa: E402

# Every wait is on a condition, at most 15 s (ms here): a page load is ~3 s and an edit's design, run and
# re-render ~1 s on this 2-core machine, so this only fails a page that never gets there, even under load.
WAIT = 15_000
SEED = SCENARIOS / "seed_two_link.toml"


def _fmt(value: float) -> str:
    """A number as the page prints it: 6 significant figures."""
    return f"{value:.6g}"


def gain_cells(K: np.ndarray) -> list[str]:
    """The cells of ``#ra-gain``'s two tables (K_p, then K_v), row label first, as the page prints them."""
    n = K.shape[0]
    return [cell for block in (K[:, :n], K[:, n:]) for i in range(n)
            for cell in [f"joint {i + 1}", *map(_fmt, block[i])]]


def seed_K(**changes) -> np.ndarray:
    """K of the seed scenario with ``changes`` to its spec, from the library (not the studio)."""
    with open(SEED, "rb") as f:
        spec = parse_scenario(tomllib.load(f), source=str(SEED)).spec
    return design_pole_clustering(dataclasses.replace(spec, **changes)).K


@dataclasses.dataclass
class Tab:
    page: object
    errors: list


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield browser
        browser.close()


@pytest.fixture(scope="module")
def seed_url():
    """The default scenario's server (the dissertation's seed_two_link.toml), killed at the end."""
    server = StudioProcess()
    try:
        yield server.url()
    finally:
        server.kill()


@pytest.fixture(scope="module")
def pid_url():
    """The single-joint PID scenario's server: started only where its test runs."""
    server = StudioProcess(SCENARIOS / "seed_one_link_pid.toml")
    try:
        yield server.url()
    finally:
        server.kill()


@pytest.fixture
def tab(browser):
    """A fresh page (its own session on the server) recording uncaught page errors and console errors."""
    context = browser.new_context(viewport={"width": 1400, "height": 1800}, accept_downloads=True)
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(f"pageerror: {exc}"))
    page.on("console", lambda message: errors.append(f"console: {message.text}") if message.type == "error"
            else None)
    yield Tab(page, errors)
    context.close()


def _open(tab: Tab, url: str):
    """The page at ``url`` with the seed's gain drawn; its ``#ra-gain`` cells."""
    tab.page.goto(url)
    cells = tab.page.locator("#ra-gain td")
    expect(cells).to_have_text(gain_cells(seed_K()), timeout=WAIT)
    return cells


def _enter(tab: Tab, label: str, text: str) -> None:
    box = tab.page.get_by_label(label, exact=True)
    box.fill(text)
    box.press("Enter")


def test_the_page_loads_without_errors_and_shows_the_dissertations_gain(tab, seed_url):
    cells = _open(tab, seed_url)
    expect(cells.nth(1)).to_have_text("950.182")   # K11 of the dissertation (r = 0.6)
    expect(tab.page.locator("#ra-certificate")).to_contain_text("certificate holds", timeout=WAIT)
    expect(tab.page.get_by_label("r", exact=True)).to_have_value("0.6")
    tab.page.wait_for_load_state("networkidle")   # every script and model fetched and run
    assert tab.errors == []


def test_changing_r_shows_the_new_gain(tab, seed_url):
    cells = _open(tab, seed_url)
    _enter(tab, "r", "0.55")
    expect(cells).to_have_text(gain_cells(seed_K(r=0.55)), timeout=WAIT)
    # the edit's own status (the page's first says "arm scenario. designed and simulated ..."): the run's
    expect(tab.page.locator(".ra-status")).to_contain_text("(success)", timeout=WAIT)
    assert tab.errors == []


def test_an_infeasible_epsilon1_is_refused_beside_its_control_then_recovers(tab, seed_url):
    cells = _open(tab, seed_url)
    page = tab.page
    status, note = page.locator(".ra-status"), page.locator(".ra-note").filter(has_text="violates (4.15)")
    _enter(tab, "epsilon1", "0.02")
    expect(status).to_contain_text("not applied", timeout=WAIT)
    expect(status).to_contain_text("(4.15)")
    expect(note).to_have_count(1, timeout=WAIT)
    expect(note).to_contain_text("epsilon1 = 0.02 violates (4.15)")
    # beside the control: under the epsilon1 box, in its column (measured 5 px below it; the next control's
    # note starts ~110 px below, so 60 px tells them apart)
    box = page.get_by_label("epsilon1", exact=True).bounding_box()
    where = note.bounding_box()
    assert 0 <= where["y"] - (box["y"] + box["height"]) <= 60, (box, where)
    assert where["x"] < box["x"] + box["width"] and box["x"] < where["x"] + where["width"], (box, where)
    expect(cells).to_have_text(gain_cells(seed_K()))   # the last valid design stays on screen

    _enter(tab, "epsilon1", "0.012")   # back to a valid value (the file's): applied, the message gone
    expect(status).to_contain_text("designed and simulated", timeout=WAIT)   # only an applied edit says so
    expect(status).not_to_contain_text("not applied")
    expect(note).to_have_count(0)
    expect(page.locator(".ra-error")).to_have_count(0)
    expect(cells).to_have_text(gain_cells(seed_K()))
    expect(page.locator(".ra-note").filter(has_text="(4.15): 0 < epsilon1 < 0.0125")).to_have_count(1)
    assert tab.errors == []


def test_the_downloaded_toml_loads_back_to_the_design_on_the_page(tab, seed_url, tmp_path):
    cells = _open(tab, seed_url)
    _enter(tab, "r", "0.55")
    expect(cells).to_have_text(gain_cells(seed_K(r=0.55)), timeout=WAIT)
    with tab.page.expect_download(timeout=WAIT) as download:
        tab.page.get_by_text("download scenario.toml").click()
    assert download.value.suggested_filename == "scenario.toml"
    path = tmp_path / "scenario.toml"
    download.value.save_as(path)
    scenario = parse_scenario(tomllib.loads(path.read_text("utf-8")), source=str(path))
    assert scenario.spec.r == 0.55
    K = design_pole_clustering(scenario.spec).K
    np.testing.assert_allclose(K, seed_K(r=0.55), **EXACT)
    assert cells.all_inner_texts() == gain_cells(K)   # what the page shows is the file's design
    assert tab.errors == []


def test_a_full_page_screenshot_is_a_png(tab, seed_url, tmp_path):
    _open(tab, seed_url)
    path = tmp_path / "studio.png"
    tab.page.screenshot(path=path, full_page=True)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    assert width == 1400 and height >= 1800   # the viewport's width, at least its height (the full page)
    from PIL import Image   # matplotlib's dependency, so installed with robustarm

    with Image.open(path) as image:   # not a blank page: the tables, plots and text draw many colours
        assert len(image.convert("RGB").getcolors(maxcolors=1 << 24)) > 100


def test_the_single_joint_page_loads_without_errors(tab, pid_url):
    design = design_joint(load_scenario(SCENARIOS / "seed_one_link_pid.toml"))
    tab.page.goto(pid_url)
    expect(tab.page.locator(".ra-status")).to_contain_text("pid scenario", timeout=WAIT)
    body = tab.page.locator("body")
    for value in (design.gains.Kp, design.gains.Ki, design.gains.Kd):
        expect(body).to_contain_text(_fmt(value), timeout=WAIT)
    expect(tab.page.get_by_label("tuning", exact=True)).to_have_value("ziegler_nichols")
    tab.page.wait_for_load_state("networkidle")
    assert tab.errors == []


def test_a_heavy_upload_freezes_no_other_page_stops_at_the_budget_and_sigterm_still_stops_the_server(browser,
                                                                                                     tmp_path):
    """The upload that froze the studio (the uncertainty scenario with max_cells = 10,000,000: minutes of
    bounds): computed off the event loop, so meanwhile the server serves a new page and another page's edit
    within 2 s each; stopped at the page's budget with the message; and SIGTERM while such a computation runs
    stops the server within 5 s, exit 0, its computation's process gone. The server asks a token (given with
    --token): the page, its live connection and its edits work with it, and without it the page is 403.""" 
    import signal
    import time
    import urllib.error
    import urllib.request

    heavy = tmp_path / "heavy.toml"
    heavy.write_text((SCENARIOS / "seed_two_link_uncertainty.toml").read_text().replace(
        "[uncertainty]\n", "[uncertainty]\nmax_cells = 10000000\n"))
    server = StudioProcess("--budget", "5", "--token", "a-long-token-1")   # a given token, through the browser
    pages = []
    try:
        url = server.url()
        assert url.endswith("/studio?token=a-long-token-1")
        with pytest.raises(urllib.error.HTTPError, match="403"):
            urllib.request.urlopen(url.split("?")[0], timeout=30)
        for _ in range(2):
            pages.append(browser.new_context(viewport={"width": 1400, "height": 1800}).new_page())
            pages[-1].goto(url)
        first, second = pages
        for page in pages:
            expect(page.locator("#ra-gain td")).to_have_text(gain_cells(seed_K()), timeout=WAIT)

        def serve_and_edit(r: float) -> tuple[float, float]:
            """Seconds to serve a new page, and for the other page's edit of r to show its gain."""
            start = time.monotonic()
            with urllib.request.urlopen(url, timeout=30) as response:
                assert response.status == 200 and "robustarm studio" in response.read().decode("utf-8")
            served = time.monotonic() - start
            box = second.get_by_label("r", exact=True)
            box.fill(str(r))
            start = time.monotonic()
            box.press("Enter")
            expect(second.locator("#ra-gain td")).to_have_text(gain_cells(seed_K(r=r)), timeout=WAIT)
            return served, time.monotonic() - start

        idle = serve_and_edit(0.58)   # this machine's own pace, nothing computing
        first.locator("input[type=file]").set_input_files(str(heavy))
        expect(first.locator(".ra-status")).to_contain_text("computing", timeout=WAIT)
        busy = serve_and_edit(0.55)   # while the heavy computation runs
        expect(first.locator(".ra-status")).to_contain_text("computing")   # still at the heavy one
        # within 2 s each; on a machine loaded by other work (the suite's other worker), within twice the idle pace
        assert all(b < max(2.0, 2.0 * i) for b, i in zip(busy, idle)), (busy, idle)

        expect(first.locator(".ra-status")).to_contain_text("bounds: ", timeout=WAIT)   # its progress, as on stderr
        expect(first.locator(".ra-status")).to_contain_text("stopped after 5 s: raise the budget", timeout=WAIT)
        expect(first.locator("#ra-gain td")).to_have_text(gain_cells(seed_K()))   # the last valid design

        again = tmp_path / "heavy_again.toml"   # another file (the same bytes would change nothing)
        again.write_text(heavy.read_text() + "# again\n")
        first.locator("input[type=file]").set_input_files(str(again))   # computing again, then SIGTERM
        expect(first.locator(".ra-status")).to_contain_text("computing", timeout=WAIT)
        children, waited = children_of(server.process.pid), time.monotonic() + 4.0
        while not children and time.monotonic() < waited:   # "computing" shows as the process starts: under the
            time.sleep(0.05)                                  # suite's load its fork may come a moment later
            children = children_of(server.process.pid)
        assert children   # the computation's process
        start = time.monotonic()
        server.process.send_signal(signal.SIGTERM)
        assert server.process.wait(timeout=20) == 0
        assert time.monotonic() - start < 5.0
        assert server.stdout[-1] == "robustarm studio: stopped\n"
        time.sleep(0.5)
        assert not [c for c in children if alive(c)]   # no process left
    finally:
        for page in pages:
            page.context.close()
        server.kill()


def test_an_upload_over_the_size_limit_gets_its_message_on_the_page(tab, seed_url, tmp_path):
    """20 MiB (over the 16 MiB scenario-file limit, under the live connection's message size): refused on
    the page with the limit, the design on screen kept (it used to close the connection without a word)."""
    from robustarm.limits import TOML_BYTES

    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (20 * 1024 * 1024) + "\n")
    cells = _open(tab, seed_url)
    tab.page.locator("input[type=file]").set_input_files(str(big))
    expect(tab.page.locator(".ra-status")).to_contain_text(f"upload refused — big.toml: cannot read scenario: "
                                                           f"larger than {TOML_BYTES} bytes", timeout=WAIT)
    expect(cells).to_have_text(gain_cells(seed_K()))
    assert tab.errors == []
