"""The Rerun web viewer opens what we write: a standard run's run.rrd and a campaign's
campaign.rrd load in headless Chromium (tools/rrd-screenshot.py) without a page error. Failed
fetches to the internet are expected offline and ignored by the script. Screenshots are kept
in the test's temporary folder for a human to look at.

Needs Debian's `chromium`; without it the check is skipped, unless GEARDYN_BROWSER=1 (CI)
makes a missing browser a failure."""
import os
import shutil
import subprocess
import sys

import pytest

# The viewer (wasm, software WebGL on 2 cores) needs about 20 s to load and draw a 6 MB run.
VIEWER_WAIT_S = 35
SCRIPT_LIMIT_S = 240


def chromium():
    found = os.environ.get("CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
    if not found:
        if os.environ.get("GEARDYN_BROWSER") == "1":
            pytest.fail("GEARDYN_BROWSER=1 but no chromium on PATH (apt-get install chromium)")
        pytest.skip("no chromium on PATH (apt-get install chromium)")
    return found


def screenshot(root, rrd, png):
    env = dict(os.environ, CHROMIUM=chromium(), RERUN_ANALYTICS="0",
               PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    r = subprocess.run([sys.executable, root / "tools/rrd-screenshot.py", rrd, png, "--wait", str(VIEWER_WAIT_S)],
                       env=env, capture_output=True, text=True, timeout=SCRIPT_LIMIT_S)
    assert r.returncode == 0, f"page errors in the web viewer:\n{r.stdout}\n{r.stderr}"
    assert png.stat().st_size > 10_000, "screenshot written"


def test_standard_run_opens_without_page_errors(geardyn, root, tmp_path):
    geardyn("run", "runs/dong2016/reference.toml", "--out", tmp_path / "std")
    screenshot(root, tmp_path / "std/run.rrd", tmp_path / "run.png")


def test_campaign_overview_opens_without_page_errors(geardyn, root, tmp_path):
    geardyn("campaign", "run", "runs/dong2016/smoke.toml", "--out", tmp_path / "smoke", "--quiet")
    screenshot(root, tmp_path / "smoke/campaign.rrd", tmp_path / "campaign.png")
