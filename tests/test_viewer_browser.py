"""plan.html in a real browser: Debian's chromium, headless, driven by playwright (no browser download).

``make test-browser`` installs both (apt-get for chromium, the ``browser`` extra for playwright) and runs
this file with ``ROUGHNAV_BROWSER_REQUIRED=1``, where a missing browser fails instead of skipping.
"""

from __future__ import annotations

import io
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from _outputs_fixture import small_plan
from roughnav.io.outputs import PlanOutputs, write_figures
from roughnav.plotting.viewer import DIV_ID

#: The flags of a quiet, offline, headless chromium.
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if os.access("/usr/bin/chromium", os.X_OK) else None


def _missing() -> str | None:
    """Why the browser test cannot run here, or None."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed"
    if _chromium() is None:
        return "chromium is not installed"
    return None


_WHY = _missing()
if _WHY is not None:
    if os.environ.get("ROUGHNAV_BROWSER_REQUIRED"):
        raise RuntimeError(f"{_WHY}: make test-browser installs it (apt-get install chromium, pip extra 'browser')")
    pytest.skip(f"{_WHY}: run `make test-browser` (installs chromium and playwright)", allow_module_level=True)

from playwright.sync_api import sync_playwright

_PLOT = f"document.getElementById('{DIV_ID}')"


@pytest.fixture(scope="module")
def page_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("browser")
    problem, plan = small_plan(folder)
    assert "plan.html" in write_figures(folder, PlanOutputs.of_plan(problem, plan))
    return folder / "plan.html"


def _state(page) -> dict:
    return page.evaluate(
        f"""() => {{
            const gd = {_PLOT};
            const pose = gd.data.find(t => t.name === 'pose (slider)');
            const s = gd.layout.sliders[0];
            return {{active: s.active, label: s.steps[s.active].label, text: gd.layout.annotations[0].text,
                     x: Array.from(pose.x), y: Array.from(pose.y), steps: s.steps.length}};
        }}"""
    )


def test_plan_html_in_headless_chromium(page_file: Path, tmp_path: Path) -> None:
    problems: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=_chromium(), args=CHROMIUM_ARGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": 1100, "height": 750})
            page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
            page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
            page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
            # offline: any request but the file itself is refused (and would be reported)
            page.route(
                "**/*", lambda route: route.continue_() if route.request.url.startswith("file:") else route.abort()
            )
            page.goto(page_file.as_uri())
            page.wait_for_function(
                f"() => {_PLOT} && {_PLOT}._fullLayout && {_PLOT}.querySelector('.slider-rail-rect')"
            )
            before = _state(page)
            assert before["active"] == 0 and before["steps"] > 10
            assert "configuration 0</b>" in before["text"]

            # move the slider as a user does: a click on its rail, 70 % along
            rail = page.locator(f"#{DIV_ID} .slider-rail-rect").bounding_box()
            assert rail is not None
            page.mouse.click(rail["x"] + 0.7 * rail["width"], rail["y"] + rail["height"] / 2)
            # the slider's position changes first, the update it triggers (readout, pose) then
            page.wait_for_function(
                f"() => {{ const gd = {_PLOT}, s = gd.layout.sliders[0], k = s.active;"
                f" const want = `configuration ${{s.steps[k].label}}</b>`;"
                f" return k > 0 && gd.layout.annotations[0].text.includes(want); }}"
            )
            after = _state(page)
            assert after["active"] > before["active"]
            assert after["text"] != before["text"] and f"configuration {after['label']}</b>" in after["text"]
            assert (after["x"], after["y"]) != (before["x"], before["y"])  # the chassis outline moved

            png = page.screenshot()
        finally:
            browser.close()
    assert not problems, problems
    (tmp_path / "plan.png").write_bytes(png)
    from matplotlib.image import imread

    pixels = np.asarray(imread(io.BytesIO(png), format="png"))[..., :3]
    assert pixels.std() > 0.05, pixels.std()  # not blank: the terrain, the traces, the legend
    colours = np.unique((pixels * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    # the shaded 3-D surface drew: about 3000 colours here (a page of antialiased text has about 300)
    assert len(colours) > 1500, len(colours)
