"""The study report opens from disk in a real browser: headless Chromium (Debian's ``chromium``
package, installed here when missing) renders it, every image decodes, every section is there,
and a screenshot is taken."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from demo_extras import add_demo_studies
from rsm.report import write_report
from test_report import SECTIONS, make_study

pytestmark = pytest.mark.slow

BROWSERS = ("chromium", "chromium-browser")


def _find_browser() -> str | None:
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


def _install_chromium() -> str:
    """Install Debian's chromium when we may (root with apt-get); '' on success, else why not."""
    if shutil.which("apt-get") is None:
        return "apt-get is not available on this system"
    if hasattr(os, "geteuid") and os.geteuid() != 0:
        return "not root, so chromium cannot be installed with apt-get"
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    try:
        subprocess.run(["apt-get", "update", "-qq"], env=env, capture_output=True, timeout=600, check=True)
        subprocess.run(["apt-get", "install", "-y", "-qq", "chromium"], env=env, capture_output=True, timeout=900,
                       check=True)
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired, OSError) as exc:
        detail = getattr(exc, "stderr", b"") or b""
        tail = detail.decode(errors="replace").strip().splitlines()[-1:] if detail else []
        return f"apt-get install chromium failed: {type(exc).__name__} {' '.join(tail)}"
    return ""


@pytest.fixture(scope="module")
def browser() -> str:
    path = _find_browser()
    if path is None:
        why = _install_chromium()
        path = _find_browser()
        if path is None:
            pytest.skip(f"headless Chromium is not available: {why or 'installed, but not on PATH'}")
    return path


def _chromium(browser: str, *args: str, timeout: int = 180) -> subprocess.CompletedProcess:
    base = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--hide-scrollbars",
            "--no-first-run", "--disable-extensions"]
    return subprocess.run(base + list(args), capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory) -> Path:
    root = add_demo_studies(make_study(tmp_path_factory.mktemp("browser_study"), real_commands=True))
    return write_report(root, root / "reports" / "index.html").html_path


def test_every_image_the_page_references_exists(rendered):
    html = rendered.read_text()
    sources = re.findall(r'<img[^>]+src="([^"]+)"', html)
    assert len(sources) >= 17          # 4 residual, 8 surface, 2 D contour, force-angle, 2 diagnosis plots
    for src in sources:
        if src.startswith("data:"):
            assert src.startswith("data:image/png;base64,") and len(src) > 1000
        else:
            assert (rendered.parent / src).is_file(), src


@pytest.fixture(scope="module")
def dom(browser, rendered) -> str:
    """The page as headless Chromium built it (after its load handler ran)."""
    proc = _chromium(browser, "--virtual-time-budget=20000", "--dump-dom", rendered.resolve().as_uri())
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def test_headless_chromium_renders_every_section_with_no_broken_image(dom):
    body = re.search(r"<body([^>]*)>", dom)
    assert body, "no <body> in the rendered DOM"
    attrs = dict(re.findall(r'([\w-]+)="([^"]*)"', body.group(1)))
    assert attrs.get("data-loaded") == "yes", "the page's load handler did not run"
    n_img = len(re.findall(r"<img\b", dom))
    assert int(attrs["data-images"]) == n_img >= 10
    assert attrs["data-broken-images"] == "0"
    for key in SECTIONS:
        assert f'data-section="{key}"' in dom, key


def test_headless_chromium_renders_the_calibrated_and_the_retention_studies(dom):
    """Issue 14's sections: Table 6 beside both solvers, the optima beside Table 10, the retention
    study with its ANOVA, optimum and Table 11 comparison, each a rendered table in the page."""
    for key in ("calibration-errors", "calibrated-runs", "calibrated-optima", "calibrated-points", "retention-points",
                "retention-anova", "retention-optimum", "retention-table11"):
        assert f'data-table="{key}"' in dom, key
    table11 = dom[dom.index('data-table="retention-table11"'):]
    assert "78 / 83" in table11[:20000] and "56 / 74" in table11[:20000]


def test_headless_chromium_takes_a_screenshot(browser, rendered, tmp_path):
    shot = rendered.with_name("index_screenshot.png")
    proc = _chromium(browser, f"--screenshot={shot}", "--window-size=1400,4000", "--virtual-time-budget=20000",
                     rendered.resolve().as_uri())
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = shot.read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 50_000
    keep = os.environ.get("RSM_REPORT_SCREENSHOT")
    if keep:  # lets a developer look at what the browser drew
        shutil.copy(shot, keep)
