"""Headless Chromium (Debian's ``chromium``, installed by ``make sysdeps``) for tests of HTML pages: a
screenshot, and the decoded size of every ``<img>`` as the browser sees it (``naturalWidth``/``naturalHeight``)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

CHECK_ID = "shakerdeck-image-check"
_SCRIPT = f"""<script>
window.addEventListener('load', () => {{
  const sizes = Array.from(document.images).map(i => [i.naturalWidth, i.naturalHeight, i.complete]);
  const out = document.createElement('pre');
  out.id = '{CHECK_ID}';
  out.textContent = JSON.stringify(sizes);
  document.body.appendChild(out);
}});
</script>"""


def chromium() -> str:
    """The browser's executable; an AssertionError (not a skip) if it is missing."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    assert exe, "chromium is not installed: run `make sysdeps` (Debian package chromium)"
    return exe


def _run(args: list[str], profile: Path) -> str:
    cmd = [
        chromium(),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--no-first-run",
        "--hide-scrollbars",
        f"--user-data-dir={profile}",
        *args,
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def screenshot(page: Path, out: Path, size: tuple[int, int] = (1280, 3000)) -> Path:
    """PNG of the top ``size`` (px) of ``page`` as Chromium renders it."""
    _run(
        [f"--window-size={size[0]},{size[1]}", f"--screenshot={out}", page.resolve().as_uri()],
        out.parent / "chromium-profile",
    )
    assert out.is_file()
    return out


def image_sizes(page: Path, work: Path) -> list[tuple[int, int, bool]]:
    """(naturalWidth, naturalHeight, complete) of every ``<img>`` of ``page`` after the load event: a copy of the
    page with a small script that writes them into the DOM, read back through ``--dump-dom``."""
    html = page.read_text()
    probe = work / f"{page.stem}.probe.html"
    probe.write_text(html.replace("</body>", _SCRIPT + "</body>") if "</body>" in html else html + _SCRIPT)
    dom = _run(["--virtual-time-budget=10000", "--dump-dom", probe.resolve().as_uri()], work / "chromium-profile")
    m = re.search(rf'<pre id="{CHECK_ID}">([^<]*)</pre>', dom)
    assert m, "the page's load event never ran the check script"
    return [tuple(s) for s in json.loads(m.group(1))]
