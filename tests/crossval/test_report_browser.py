"""The quick report's ``index.html`` in a real browser (headless Chromium, ``cdp_browser``): every
image loads, nothing is logged as an error, nothing is fetched from the network, every link
leads somewhere, and a full-page screenshot shows the page. Skipped, with the reason, where
Chromium is not installed or does not start."""
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pytest

from cdp_browser import Browser, BrowserUnavailable

pytestmark = pytest.mark.browser

WIDTH = 1300


@pytest.fixture(scope="module")
def page(quick_report, tmp_path_factory):
    try:
        browser = Browser(width=WIDTH)
    except BrowserUnavailable as exc:
        pytest.skip(f"Chromium cannot run here: {exc}")
    with browser:
        rec = browser.load((quick_report.out / "index.html").resolve().as_uri())
    shot = tmp_path_factory.mktemp("browser") / "report-full.png"
    shot.write_bytes(rec["screenshot"])
    rec["screenshot_path"] = shot
    return rec


def test_every_image_loaded(page, quick_report):
    figures = sorted(p.name for p in quick_report.out.glob("*.png"))
    assert sorted(i["src"] for i in page["images"]) == figures
    bad = [i for i in page["images"] if not (i["complete"] and i["naturalWidth"] > 0)]
    assert not bad, bad


def test_no_console_error_and_nothing_from_the_network(page):
    assert not page["errors"], page["errors"]
    outside = [u for u in page["requests"] if urlparse(u).scheme not in ("file", "data")]
    assert not outside, outside


def test_every_link_leads_somewhere(page, quick_report):
    out = quick_report.out
    links = page["links"]
    for name in ("summary.md", "data/points.csv", "data/checks.csv", "data/convergence.csv"):
        assert name in links, name
    for href in links:
        if href.startswith("#"):
            assert href[1:] in page["ids"], href
        else:
            assert (out / href).is_file(), href
    # the table of contents reaches every figure
    for img in page["images"]:
        assert "#" + Path(img["src"]).stem in links, img["src"]


def test_the_verdict_and_the_failed_checks_come_first(quick_report):
    text = (quick_report.out / "index.html").read_text()
    verdict = text.index('class="verdict')
    assert verdict < text.index("<nav") and "PASS" in text[verdict:verdict + 300]


def test_the_full_page_screenshot_shows_the_page(page):
    import matplotlib.image as mpimg

    img = mpimg.imread(page["screenshot_path"])[..., :3]
    # the whole page at scale 1: as tall as the document, as wide as the window
    assert img.shape[:2] == (page["height"], WIDTH)
    # taller than the figures it holds, stacked (the layout did not collapse)
    assert page["height"] > sum(i["height"] for i in page["images"])
    ink = np.mean(img.min(axis=2) < 0.9)  # share of pixels that are not white
    assert 0.05 < ink < 0.9, ink
    top = img[:200]  # the heading and the verdict's coloured box
    assert np.mean(top.min(axis=2) < 0.9) > 0.01 and np.ptp(top) > 0.5
