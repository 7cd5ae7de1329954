"""`walkassist explore` in a real headless Chromium (the operating system's, driven by Playwright): drag a
band end, the displayed reduction against evaluate_design, the normative gait, saving and the CLI,
two independent tabs, bad values, the landscape click, comparing and exporting figures."""

import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from test_cli import invoke
from test_explore import RESOLUTION, explore_server, make_study, request

from walkassist.device import Design
from walkassist.gait import Gait
from walkassist.optimize import BatchObjective, evaluate_design

sync_api = pytest.importorskip("playwright.sync_api")
CHROMIUM = "/usr/bin/chromium"
pytestmark = pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs Debian's chromium (.ci/run installs it)")
#: Chromium's switches for a quiet, offline, sandbox-free headless run (a fresh profile per run).
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
TIMEOUT_MS = 90_000


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    root = tmp_path_factory.mktemp("explore_page")
    study = make_study(root / "study")
    with explore_server(study, "--designs", root / "designs", "--landscape-resolution", RESOLUTION) as (process, url):
        yield {"study": study, "designs": root / "designs", "url": url, "process": process,
               "catalogue": request(url, "/api/catalogue")[1]}


@pytest.fixture(scope="module")
def browser_context():
    profile = tempfile.mkdtemp(prefix="walkassist-chromium-")
    with sync_api.sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS, accept_downloads=True,
            viewport={"width": 1500, "height": 1250})
        context.set_default_timeout(TIMEOUT_MS)
        yield context
        context.close()
    shutil.rmtree(profile, ignore_errors=True)


def open_page(context, url: str):
    page = context.new_page()
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(url)
    settle(page)
    page.errors = errors
    return page


def settle(page) -> None:
    """Wait until the page has a result for its gait and no request is in flight."""
    page.wait_for_function("window.explore && window.explore.result && window.explore.requests === 0 "
                           "&& window.explore.result.gait === window.explore.gait")


def displayed_design(page) -> Design:
    d = page.evaluate("window.explore.design")
    assert d["free_length_m"] is None
    return Design(d["u1"], d["v1_m"], d["u2"], d["v2_m"], d["d_s"], d["stiffness_N_per_m"])


def gait_of(served, source: str, speed: float) -> str:
    return next(g["id"] for g in served["catalogue"]["gaits"] if g["source"] == source and g["speed_m_s"] == speed)


def drag_handle(page, end: int, leg: str, dx: float, dy: float) -> None:
    box = page.locator(f'circle.handle[data-end="{end}"][data-leg="{leg}"]').bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for step in range(1, 6):
        page.mouse.move(x + dx * step / 5, y + dy * step / 5)
    page.mouse.up()
    settle(page)


def test_drag_switch_gait_save_and_evaluate_from_the_cli(served, browser_context, tmp_path):
    page = open_page(browser_context, served["url"])
    study = served["study"]
    predicted = gait_of(served, "predicted", 1.1)
    page.select_option("#gait-select", predicted)
    settle(page)
    for field, value in (("u1", "0.5"), ("u2", "0.7")):  # thigh to pelvis, then drag end 2 onto the trunk
        page.fill(f"#{field}", value)
        page.press(f"#{field}", "Tab")
        page.wait_for_function(f"window.explore.design.{field} === {value}")
        settle(page)
    before = page.inner_text("#reduction-a")
    design_before = displayed_design(page)
    drag_handle(page, 2, "r", 15, -45)  # end 2 of the right leg's spring (on the pelvis), up onto the trunk
    design = displayed_design(page)
    assert design.u2 > 0.8 and design_before.u2 < 0.8
    assert (design.u1, design.v1) == (design_before.u1, design_before.v1)
    shown = page.inner_text("#reduction-a")
    assert shown != before and abs(float(shown[:-2])) > 0.1  # a spring across the hip and the lumbar joint
    gait = Gait.load(study / "gait_1.10")
    expected = evaluate_design(gait, design).reduction_pct
    assert shown == f"{expected:.2f} %"
    # the same number from the batched objective, an independent implementation
    batch = BatchObjective(gait)
    f = float(batch.evaluate(design.u1, design.v1, design.u2, design.v2, design.d_s, design.stiffness)[0])
    assert f"{100 * (1 - f / batch.baseline):.2f} %" == shown
    # the same design on the normative adult: the transfer
    page.select_option("#gait-select", gait_of(served, "normative", 1.1))
    settle(page)
    assert displayed_design(page) == design
    on_normative = page.inner_text("#reduction-a")
    normative_folder = study / "normative_gaits" / "gait_1.10"
    assert on_normative == f"{evaluate_design(Gait.load(normative_folder), design).reduction_pct:.2f} %"
    page.fill("#save-name", "dragged")
    page.click("#save")
    page.wait_for_function("document.getElementById('save-result').textContent.includes('saved')")
    assert "walkassist evaluate --gait" in page.inner_text("#save-result")
    result = invoke("evaluate", "--gait", str(normative_folder), "--placement", str(served["designs"] / "dragged"))
    assert result.exit_code == 0, result.output
    from_cli = re.search(r"([-\d.]+) % less", result.stdout).group(1)
    assert f"{from_cli} %" == on_normative
    page.wait_for_timeout(300)  # let the charts finish drawing
    page.screenshot(path=str(tmp_path / "explore.png"), full_page=True)
    assert (tmp_path / "explore.png").stat().st_size > 50_000
    assert page.errors == []
    page.close()


def test_two_tabs_are_independent(served, browser_context):
    first, second = open_page(browser_context, served["url"]), open_page(browser_context, served["url"])
    reduction, design = second.inner_text("#reduction-a"), second.evaluate("window.explore.design")
    first.fill("#u1", "0.45")
    first.press("#u1", "Tab")
    first.wait_for_function("window.explore.design.u1 === 0.45")
    settle(first)
    assert first.inner_text("#reduction-a") != reduction
    first.select_option("#gait-select", gait_of(served, "normative", 1.3))
    settle(first)
    second.wait_for_timeout(500)
    assert second.evaluate("window.explore.design") == design and second.inner_text("#reduction-a") == reduction
    assert second.evaluate("window.explore.gait") == served["catalogue"]["start_gait"]
    first.close()
    second.close()


def test_a_bad_value_shows_the_message_and_the_page_goes_on(served, browser_context):
    page = open_page(browser_context, served["url"])
    reduction = page.inner_text("#reduction-a")
    page.fill("#u1", "1.5")
    page.press("#u1", "Tab")
    page.wait_for_function("document.getElementById('message').className === 'error'")
    assert page.inner_text("#message") == "u1 = 1.5 is invalid: a finite number in [0.0, 1.0]"
    assert page.inner_text("#reduction-a") == reduction  # the last valid design stays shown
    page.fill("#v2", "2.5")
    page.press("#v2", "Tab")
    page.wait_for_function("window.explore.design.v2_m === 0.025")
    settle(page)
    assert page.inner_text("#message") == ""
    assert served["process"].poll() is None
    page.close()


def test_a_landscape_click_moves_the_design_to_the_cell(served, browser_context):
    page = open_page(browser_context, served["url"])
    page.select_option("#gait-select", gait_of(served, "predicted", 1.3))
    page.wait_for_function("window.explore.landscape && window.explore.landscape.gait === window.explore.gait")
    settle(page)
    land = page.evaluate("window.explore.landscape")
    grid = np.array(land["reduction_pct"], dtype=float)
    i, j = np.unravel_index(np.nanargmax(grid), grid.shape)
    edges = land["edges"]
    u1, u2 = 0.5 * (edges[i] + edges[i + 1]), 0.5 * (edges[j] + edges[j + 1])
    box = page.locator("#chart-landscape .nsewdrag").first.bounding_box()
    page.mouse.click(box["x"] + u1 * box["width"], box["y"] + (1.0 - u2) * box["height"])
    page.wait_for_function(f"window.explore.design.u1 === {land['u1'][i][j]!r}")
    settle(page)
    design = page.evaluate("window.explore.design")
    assert [design[k] for k in ("u1", "v1_m", "u2", "v2_m", "d_s")] == [land[k][i][j] for k in
                                                                       ("u1", "v1_m", "u2", "v2_m", "d_s")]
    assert page.inner_text("#reduction-a") == f"{grid[i, j]:.2f} %"
    page.close()


def test_compare_pins_a_design_and_figures_export_as_png_and_svg(served, browser_context):
    page = open_page(browser_context, served["url"])
    pinned = page.inner_text("#reduction-a")
    page.click("#pin")
    page.wait_for_function("window.explore.pinnedResult !== null")
    settle(page)
    page.fill("#k", "12")
    page.press("#k", "Tab")
    page.wait_for_function("window.explore.design.stiffness_N_per_m === 12000")
    settle(page)
    assert page.inner_text("#reduction-b") == pinned != page.inner_text("#reduction-a")
    assert page.locator("#chart-power .trace.bars").count() == 3  # without, A, B
    for target, fmt, magic in (("body", "svg", b"<svg"), ("body", "png", b"\x89PNG"),
                               ("chart-moments", "svg", b"<svg"), ("chart-landscape", "png", b"\x89PNG")):
        with page.expect_download() as download:
            page.click(f'[data-export="{target}"][data-format="{fmt}"]')
        path = download.value.path()
        content = Path(path).read_bytes()
        assert content.startswith(magic) and len(content) > 2_000, (target, fmt, content[:40])
        assert download.value.suggested_filename.endswith(f".{fmt}")
    page.close()
