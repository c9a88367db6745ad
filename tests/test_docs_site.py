"""The documentation site: MkDocs builds it strictly (a broken link or a missing page fails), and headless
Chromium renders its home page and a reference page with the navigation and the figures they show."""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import cv2
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "--site-dir", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={"PATH": "/usr/bin:/bin", "NO_MKDOCS_2_WARNING": "1", "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


NAVIGATION = ("Getting started", "Running experiments", "Campaigns", "Your controller", "Your ground station")
NAVIGATION += ("Sim-to-real", "The models", "Reference")


def _navigation(dom: str) -> list[str]:
    """The titles of the site's navigation (its sections and pages), as Material renders them."""
    primary = dom[dom.index("md-nav--primary") :]
    return re.findall(r'md-nav__link[^>]*>\s*<span class="md-ellipsis">\s*([^<]+?)\s*<', primary)


def test_the_home_page_renders_with_its_navigation_and_picture(
    site: Path, browser_dom: Callable[[Path, str], str]
) -> None:
    dom = browser_dom(site, "index.html")
    assert "The QGV digital twin" in dom and "make demo" in dom
    sections = set(_navigation(dom))
    assert set(NAVIGATION) <= sections, set(NAVIGATION) - sections
    (src,) = re.findall(r'<img[^>]*src="(images/formation\.webp)"', dom)
    image = cv2.imread(str(site / src))
    assert image is not None and image.shape[1] >= 960  # the figure the page shows decodes, at its size


def test_a_generated_reference_page_renders(site: Path, browser_dom: Callable[[Path, str], str]) -> None:
    """The scenario schema's page, generated from the code: every block a table, the pose's keys with units."""
    dom = browser_dom(site, "reference/scenario_schema/index.html")
    assert dom.count("<table>") >= 20
    assert re.search(r"<code>x_m</code>.*?\[m\]", dom, re.S)
    assert "md-nav--primary" in dom and "Scenario schema" in dom
