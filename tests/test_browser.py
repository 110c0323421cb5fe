"""The built book in a real browser: headless Chromium opens every page from file:// with no network.

Checks, on each page: no request failed and none went anywhere but ``file:``/``data:``/``blob:``;
no JavaScript error; math rendered by MathJax; every image decoded; no ipywidgets control (it could
not respond without a kernel); the animation player's controls present. The explorers (pfslam.explorer)
answer: moving a slider or picking from a menu changes the figure. At 400 px the sidebar button opens
the navigation. A screenshot of each page goes to
``build/screenshots/`` for a person to look at. Search is checked on ``search.html``.

Needs the built book (``make book``; ``make test`` builds it first) and ``/usr/bin/chromium``
(Debian package ``chromium``): skipped with the reason when absent, failed under CI.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parent.parent
HTML = REPO / "book" / "_build" / "html"
SCREENSHOTS = REPO / "build" / "screenshots"
CHROMIUM = Path(os.environ.get("PFSLAM_CHROMIUM", "/usr/bin/chromium"))
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
LOCAL_SCHEMES = ("file:", "data:", "blob:", "about:")

pytestmark = [pytest.mark.book, pytest.mark.slow]


def _under_ci() -> bool:
    return os.environ.get("CI", "").lower() in {"1", "true", "yes"}


def _need(ok: bool, why: str) -> None:
    if not ok:
        if _under_ci():
            pytest.fail(why + " — CI must build the book and install chromium (.ci/run)")
        pytest.skip(why)


def _pages() -> list[Path]:
    """Every content page of the built book (not the generated index, search or redirect pages)."""
    if not HTML.exists():
        return []
    skip = {"genindex.html", "search.html", "index.html"}
    return sorted(p for p in HTML.rglob("*.html") if p.name not in skip and "_static" not in p.parts)


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    _need((HTML / "index.html").exists(), f"the book is not built ({HTML / 'index.html'} missing; run `make book`)")
    _need(CHROMIUM.exists(), f"{CHROMIUM} not found (apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


class PageLog:
    """What a page asked for and what went wrong while it loaded."""

    def __init__(self, page: Any) -> None:
        self.remote: list[str] = []
        self.failed: list[str] = []
        self.errors: list[str] = []
        page.on("request", self._request)
        page.on("requestfailed", lambda r: self.failed.append(f"{r.url} ({r.failure})"))
        page.on("pageerror", lambda e: self.errors.append(str(e)))
        page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)

    def _request(self, request: Any) -> None:
        if not request.url.startswith(LOCAL_SCHEMES):
            self.remote.append(request.url)


def _open(browser: Any, url: str) -> tuple[Any, Any, PageLog]:
    context = browser.new_context(viewport={"width": 1280, "height": 900}, offline=True)
    # belt and braces: abort anything not local, so that the test never depends on the network
    context.route(re.compile(r"^(https?|wss?|ftp)://"), lambda route: route.abort())
    page = context.new_page()
    log = PageLog(page)
    page.goto(url, wait_until="load")
    page.wait_for_load_state("networkidle")
    return context, page, log


@pytest.fixture(scope="module", autouse=True)
def _fresh_screenshots() -> None:
    if SCREENSHOTS.exists():
        shutil.rmtree(SCREENSHOTS)
    SCREENSHOTS.mkdir(parents=True)


def _screenshot_name(page_path: Path) -> str:
    return "--".join(page_path.relative_to(HTML).with_suffix(".png").parts)


@pytest.mark.parametrize("page_path", _pages(), ids=lambda p: str(p.relative_to(HTML)))
def test_page_renders_offline(browser: Any, page_path: Path) -> None:
    source = page_path.read_text()
    context, page, log = _open(browser, page_path.as_uri())
    try:
        if "math notranslate" in source:
            page.wait_for_function("() => window.MathJax && MathJax.startup && MathJax.startup.promise")
            page.evaluate("() => MathJax.startup.promise")
            assert page.locator("mjx-container").count() > 0, "MathJax rendered no math"
            assert page.locator("mjx-merror").count() == 0, "MathJax reports a TeX error"
        # an ipywidgets view in the static page would be a control that moves while its figure cannot
        # (no kernel): explorers are pfslam.explorer's precomputed HTML, the live interact cell is removed
        assert 'type="application/vnd.jupyter.widget-view+json"' not in source, \
            "an ipywidgets control is shown: it cannot respond without a kernel (use pfslam.explorer)"
        if 'class="animation"' in source:
            for title in ("Play", "Pause", "Next frame", "Previous frame", "Last frame", "First frame"):
                assert page.locator(f".anim-buttons button[title='{title}']").count() >= 1, f"no {title!r} button"
        page.wait_for_function("() => [...document.images].every(i => i.complete)")
        broken = page.evaluate("() => [...document.images].filter(i => !(i.naturalWidth > 0)).map(i => i.src.slice(0, 80))")
        assert broken == [], f"images that did not decode: {broken}"
        page.screenshot(path=str(SCREENSHOTS / _screenshot_name(page_path)), full_page=True)
    finally:
        context.close()
    assert log.remote == [], f"requests to non-file URLs: {log.remote}"
    assert log.failed == [], f"failed requests: {log.failed}"
    assert log.errors == [], f"JavaScript errors: {log.errors}"


def _explorer_pages() -> list[Path]:
    return [p for p in _pages() if 'class="pfslam-explorer"' in p.read_text()]


@pytest.mark.parametrize("page_path", _explorer_pages(), ids=lambda p: str(p.relative_to(HTML)))
def test_explorers_change_their_figure_without_a_kernel(browser: Any, page_path: Path) -> None:
    """Every control of every explorer on the page: moved (keyboard) or picked (menu), the figure changes."""
    context, page, log = _open(browser, page_path.as_uri())
    try:
        explorers = page.locator(".pfslam-explorer")
        for e in range(explorers.count()):
            explorer = explorers.nth(e)
            explorer.scroll_into_view_if_needed()
            moved = 0
            img = explorer.locator("img")
            for kind in ("input[type=range]", "select"):
                controls = explorer.locator(kind)
                for c in range(controls.count()):
                    control = controls.nth(c)
                    before = img.get_attribute("src")
                    if kind == "select":
                        options = control.locator("option")
                        current = control.input_value()
                        other = next(options.nth(i).get_attribute("value") for i in range(options.count())
                                     if options.nth(i).get_attribute("value") != current)
                        control.select_option(other)
                    else:
                        control.focus()
                        start = control.input_value()
                        page.keyboard.press("End" if start != control.get_attribute("max") else "Home")
                        assert control.input_value() != start, "the slider did not move"
                    after = img.get_attribute("src")
                    # equal figures are stored once: a move may show the same figure, but not for every control
                    moved += after != before
                    page.wait_for_function("img => img.complete && img.naturalWidth > 0", arg=img.element_handle())
            assert moved >= 1, f"no control of explorer {e} changed its figure"
        page.screenshot(path=str(SCREENSHOTS / ("explorer--" + _screenshot_name(page_path))), full_page=False)
    finally:
        context.close()
    assert log.errors == [] and log.remote == [] and log.failed == [], (log.errors, log.remote, log.failed)


def test_index_and_search(browser: Any) -> None:
    """index.html leads to the intro, and the offline search finds a chapter."""
    context, page, log = _open(browser, (HTML / "index.html").as_uri())
    try:
        page.wait_for_url(re.compile(r"intro\.html$"))
        page.goto((HTML / "search.html").as_uri() + "?q=stratified", wait_until="load")
        page.wait_for_selector("#search-results li", timeout=20_000)
        results = page.locator("#search-results li").all_inner_texts()
        page.screenshot(path=str(SCREENSHOTS / "search.png"), full_page=True)
    finally:
        context.close()
    assert any("Resampling" in r for r in results), results
    assert log.remote == [] and log.failed == [] and log.errors == [], (log.remote, log.failed, log.errors)


def test_every_chapter_has_a_page() -> None:
    """Every chapter in _toc.yml was built (the parametrized tests above cover what was built)."""
    from pfslam.report.driver import toc_chapters

    _need(HTML.exists(), "the book is not built (run `make book`)")
    built = {p.stem for p in _pages()}
    assert set(toc_chapters(REPO / "book")) <= built


def test_a_remote_load_is_caught(browser: Any, tmp_path: Path) -> None:
    """The checks above can fail: a page that asks the network is seen, and its request fails."""
    page_path = tmp_path / "remote.html"
    page_path.write_text('<html><body><img src="https://example.invalid/x.png"><img src="missing.png"></body></html>')
    context, page, log = _open(browser, page_path.as_uri())
    try:
        broken = page.evaluate("() => [...document.images].filter(i => !(i.naturalWidth > 0)).length")
    finally:
        context.close()
    assert log.remote == ["https://example.invalid/x.png"]
    assert broken == 2 and any("missing.png" in f for f in log.failed)


@pytest.mark.parametrize("chapter", ["03_prediction", "06_mapping"])
def test_the_sidebar_button_opens_the_navigation_on_a_phone(browser: Any, chapter: str) -> None:
    """At 400 px the chapter list is hidden; the visible sidebar button shows it (book/_js/sidebar-toggle-fix.js)."""
    page_path = HTML / "_generated" / f"{chapter}.html"
    _need(page_path.exists(), f"{page_path} was not built")
    context = browser.new_context(viewport={"width": 400, "height": 800}, offline=True)
    context.route(re.compile(r"^(https?|wss?|ftp)://"), lambda route: route.abort())
    page = context.new_page()
    log = PageLog(page)
    try:
        page.goto(page_path.as_uri(), wait_until="load")
        page.wait_for_load_state("networkidle")
        link = page.locator("nav.bd-docs-nav a", has_text="Resampling")  # a chapter in the site navigation
        assert not link.is_visible(), "the navigation shows without the button at 400 px"
        button = page.locator(".primary-toggle:visible")
        assert button.count() == 1, "one sidebar button is visible at 400 px"
        button.click()
        link.wait_for(state="visible", timeout=5_000)
        box = link.bounding_box()
        assert box is not None and 0 <= box["x"] < 400, box
        page.screenshot(path=str(SCREENSHOTS / f"phone-{chapter}.png"))
        page.keyboard.press("Escape")  # the dialog closes again
        link.wait_for(state="hidden", timeout=5_000)
    finally:
        context.close()
    assert log.errors == [] and log.remote == [], (log.errors, log.remote)
