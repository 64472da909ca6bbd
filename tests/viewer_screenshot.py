"""Stream a run to the web viewer, open it in headless Chromium and save the page as PNG:
``python tests/viewer_screenshot.py SCENE STEPS OUT.png`` (the README's picture)."""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from devtools import Browser
from granflow_builtins.record_rerun import RerunRecorder

import granflow
from granflow.record import viewer

WIDTH, HEIGHT = 1600, 1000
SETTLE_S = 20.0


def screenshot(scene: str, steps: int, out: Path) -> None:
    """Run ``scene`` for ``steps``, streaming to a web viewer open in a browser, and save
    the page at ``out`` once the run has ended."""
    served = viewer.start_web()
    with tempfile.TemporaryDirectory() as tmp:
        browser = Browser(Path(tmp) / "profile", str(served.web_url), WIDTH, HEIGHT)
        try:
            time.sleep(SETTLE_S)
            sim = granflow.Simulation(
                granflow.load_scene(scene),
                observers=[RerunRecorder(stream_to=served.grpc_url)],
                output_dir=Path(tmp) / "run",
            )
            sim.run(steps)
            sim.finish()
            time.sleep(SETTLE_S)
            out.write_bytes(browser.screenshot())
        finally:
            browser.close()
            served.stop()


if __name__ == "__main__":
    screenshot(sys.argv[1], int(sys.argv[2]), Path(sys.argv[3]))
