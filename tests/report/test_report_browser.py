"""The HTML report as a browser shows it: headless Chromium loads the page, every image decodes at
the size its PNG file declares, and the thesis-numbers table renders one row per number.

Chromium is Debian's ``chromium`` package; the fixture installs it with apt when it is absent and
this process may (root), and skips with the reason only where it cannot be installed."""
from __future__ import annotations

import json
import os
import re
import shutil
import struct
import subprocess
from pathlib import Path

import pytest
from helpers import unavailable

#: Runs in the page once it has loaded: scrolls every image into view (the report's images are
#: lazy, as a reader scrolling would load them), waits for each to load or fail, then writes what
#: it found into the DOM, which ``--dump-dom`` prints.
PROBE = """<script>
window.addEventListener('load', async () => {
  const images = [...document.images];
  for (const image of images) { image.scrollIntoView(); await new Promise(r => setTimeout(r, 20)); }
  await Promise.all(images.map(image => image.complete ? null :
      new Promise(r => { image.addEventListener('load', r); image.addEventListener('error', r); })));
  const table = document.querySelector('table.numbers');
  const found = {
    images: images.map(i => ({src: i.getAttribute('src'), width: i.naturalWidth,
                               height: i.naturalHeight, ok: i.complete && i.naturalWidth > 0})),
    table_rows: table ? table.rows.length : -1,
    table_height: table ? table.getBoundingClientRect().height : 0,
    first_cells: table && table.rows.length > 1 ? [...table.rows[1].cells].map(c => c.innerText) : [],
  };
  const out = document.createElement('pre');
  out.id = 'cableloop-probe';
  out.textContent = JSON.stringify(found);
  document.body.appendChild(out);
});
</script>"""


def _install_chromium() -> str | None:
    """Debian's chromium through apt, if this process may; the reason when it cannot."""
    if os.name != "posix" or shutil.which("apt-get") is None:
        return "no apt-get on this machine to install Debian's chromium package"
    if os.geteuid() != 0:
        return "chromium is not installed and installing it needs root (apt-get install chromium)"
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for command in (["apt-get", "install", "-y", "-q", "--no-install-recommends", "chromium"],
                    ["apt-get", "update", "-q"],
                    ["apt-get", "install", "-y", "-q", "--no-install-recommends", "chromium"]):
        done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=900)
        if done.returncode == 0 and command[1] == "install":
            return None
    return f"apt-get install chromium failed: {done.stderr.strip().splitlines()[-1:]}"


@pytest.fixture(scope="session")
def chromium() -> str:
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    if found is None:
        reason = _install_chromium()
        if reason is not None:
            unavailable(reason)
        found = shutil.which("chromium")
    assert found, "apt-get installed chromium but it is not on PATH"
    return found


def browse(chromium: str, page: Path, tmp_path: Path) -> dict:
    """What the probe found in ``page`` (a copy with the probe appended is opened)."""
    probed = page.with_name("probed_" + page.name)
    probed.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    done = subprocess.run(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--disable-dev-shm-usage", f"--user-data-dir={tmp_path / 'profile'}",
         "--virtual-time-budget=20000", "--window-size=1200,900", "--dump-dom", probed.as_uri()],
        capture_output=True, text=True, timeout=180)
    match = re.search(r'<pre id="cableloop-probe">(.*?)</pre>', done.stdout, re.S)
    assert match, f"the page's probe did not run (chromium exit {done.returncode}): {done.stderr[-800:]}"
    return json.loads(match.group(1).replace("&amp;", "&").replace("&lt;", "<").replace("&gt;", ">"))


def png_size(path: Path) -> tuple[int, int]:
    """Width and height from the PNG's IHDR chunk (independent of the browser)."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", head[16:24])


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from cableloop_sim.report.html import build_report
    out = tmp_path_factory.mktemp("report")
    # one analysis per kind of figure: a planar map, a spatial one, a curve plot
    built = build_report(out, quick=True, show_progress=False,
                         names=["workspace_symmetric", "decoupled_stiffness", "xlim_qs"])
    return built


def test_every_image_loads_and_the_table_renders(chromium, report, tmp_path):
    found = browse(chromium, report.index, tmp_path)
    sources = [image["src"] for image in found["images"]]
    assert sorted(sources) == sorted(f"figures/{name}.png" for name in report.figures)
    for image in found["images"]:
        assert image["ok"], f"{image['src']} did not load in the browser"
        assert (image["width"], image["height"]) == png_size(report.index.parent / image["src"])
    assert found["table_rows"] == len(report.rows) + 1  # a header row and one per number
    assert found["table_height"] > 20 * len(report.rows)  # laid out, not collapsed
    assert found["first_cells"] and any(cell.strip() for cell in found["first_cells"])


def test_the_probe_sees_a_broken_image(chromium, report, tmp_path):
    """The check above can fail: a figure cut short is reported as not loading."""
    broken = tmp_path / "broken"
    shutil.copytree(report.index.parent, broken)
    victim = broken / "figures" / "xlim_qs.png"
    victim.write_bytes(victim.read_bytes()[:100])
    found = browse(chromium, broken / "index.html", tmp_path)
    status = {image["src"]: image["ok"] for image in found["images"]}
    assert status.pop("figures/xlim_qs.png") is False
    assert all(status.values())
