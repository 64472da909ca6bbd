"""A real browser on the web viewer: headless Chromium, driven over the DevTools protocol,
opens the web viewer served on 127.0.0.1; a short run streams to it; the screenshot is
checked against the run's MCAP record."""

from __future__ import annotations

import io
import os
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from devtools import CHROMIUM, Browser
from granflow_builtins.record_mcap import McapRecorder
from granflow_builtins.record_rerun import RerunRecorder
from scipy import ndimage

import granflow
from granflow.record import colors, layout, viewer
from granflow.record import rerun_log as rl
from granflow.record.model import Frame, RunInfo
from granflow.record.reader import read_record

pytest.importorskip("websocket", reason="the browser test needs websocket-client")
Image = pytest.importorskip("PIL.Image", reason="the browser test needs Pillow")
pytestmark = pytest.mark.skipif(
    not os.access(CHROMIUM, os.X_OK), reason=f"no Chromium at {CHROMIUM}"
)

WIDTH, HEIGHT = 1600, 1000
STEPS = 6000
TOLERANCE_PX = 2  # how far a drawn disc edge may lie from the recorded one
RENDER_TIMEOUT_S = 180.0
# A pixel belongs to a drawing where it differs from the white background by this much.
INK = 60


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("browser") / "run"


@pytest.fixture(scope="module")
def screenshot(run_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[np.ndarray]:
    """The page of a web viewer opened before the run, that the run streams to."""
    served = viewer.start_web()
    browser = None
    try:
        browser = Browser(tmp_path_factory.mktemp("profile"), str(served.web_url), WIDTH, HEIGHT)
        _wait_for_page(browser)
        sim = granflow.Simulation(
            granflow.load_scene("small_hopper"),
            observers=[McapRecorder(), RerunRecorder(stream_to=served.grpc_url)],
            output_dir=run_dir,
        )
        sim.run(STEPS)
        sim.finish()
        yield _settled(browser)
    finally:
        if browser is not None:
            browser.close()
        served.stop()
    assert browser is not None and browser.process.poll() is not None
    assert served.process.poll() is not None


def _wait_for_page(browser: Browser) -> None:
    """Until the viewer's page has drawn anything at all."""
    deadline = time.monotonic() + RENDER_TIMEOUT_S
    while time.monotonic() < deadline:
        shot = np.asarray(Image.open(io.BytesIO(browser.screenshot())).convert("RGB"))
        if _ink(shot).any():
            return
        time.sleep(1.0)
    pytest.fail(f"the web viewer's page stayed blank for {RENDER_TIMEOUT_S:.0f} s")


def _settled(browser: Browser) -> np.ndarray:
    """The page once the 2D view has drawn and two screenshots in a row agree."""
    deadline = time.monotonic() + RENDER_TIMEOUT_S
    previous = None
    while time.monotonic() < deadline:
        time.sleep(2.0)
        shot = np.asarray(Image.open(io.BytesIO(browser.screenshot())).convert("RGB"))
        if _ink(_panel(shot)).sum() > 1000 and previous is not None:
            if np.array_equal(shot, previous):
                return shot
        previous = shot
    pytest.fail(f"the web viewer drew nothing stable within {RENDER_TIMEOUT_S:.0f} s")


def _panel(shot: np.ndarray) -> np.ndarray:
    """The left half below the view's title bar and above the time panel."""
    return shot[70 : HEIGHT - 70, : WIDTH // 2]


def _ink(image: np.ndarray) -> np.ndarray:
    return np.max(255 - image.astype(int), axis=-1) > INK


def _final(run_dir: Path) -> tuple[RunInfo, Frame]:
    record = read_record(run_dir / "run.mcap")
    return record.info, list(record.frames())[-1]


def _discs(info: RunInfo, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
    """Centres (complex) and radii of every disc drawn: the walls and the final frame."""
    centres = np.concatenate((info.walls_pos, frame.pos))
    radii = 0.5 * np.concatenate((info.walls_diam, frame.diam))
    return centres, radii


def _draw(centres: np.ndarray, radii: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The union of discs given in pixels, as a boolean image."""
    mask = np.zeros(shape, bool)
    rows, cols = np.indices(shape)
    for c, r in zip(centres, radii, strict=True):
        y0, y1 = int(max(c.imag - r - 1, 0)), int(min(c.imag + r + 2, shape[0]))
        x0, x1 = int(max(c.real - r - 1, 0)), int(min(c.real + r + 2, shape[1]))
        if y0 < y1 and x0 < x1:
            d2 = (cols[y0:y1, x0:x1] - c.real) ** 2 + (rows[y0:y1, x0:x1] - c.imag) ** 2
            mask[y0:y1, x0:x1] |= d2 <= r * r
    return mask


def _to_pixels(z: np.ndarray, fit: tuple[float, float, float]) -> np.ndarray:
    """World (y up) to panel pixels (y down): x' = ox + s x, y' = oy - s y."""
    s, ox, oy = fit
    return (ox + s * z.real) + 1j * (oy - s * z.imag)


def _first_guess(ink: np.ndarray, info: RunInfo) -> tuple[float, float, float]:
    """The mapping that puts the walls' extent on the first block of inked columns (the
    colour bar comes after a blank gap) with the topmost wall disc on the topmost ink."""
    low, high = layout.wall_extent(info)  # type: ignore[misc]
    columns = np.flatnonzero(ink.any(axis=0))
    gaps = np.flatnonzero(np.diff(columns) > 1)
    x0, x1 = columns[0], columns[gaps[0]] if len(gaps) else columns[-1]
    s = (x1 + 1 - x0) / (high.real - low.real)
    top = np.flatnonzero(ink[:, x0 : x1 + 1].any(axis=1))[0]
    return s, x0 - s * low.real, top + s * high.imag


def _fit(ink: np.ndarray, info: RunInfo, frame: Frame) -> tuple[float, float, float]:
    """The mapping, refined from the first guess by the best overlap of drawn and seen."""
    centres, radii = _discs(info, frame)
    s0, ox0, oy0 = _first_guess(ink, info)
    best, best_score = (s0, ox0, oy0), -1.0
    for ds in np.linspace(-0.01, 0.01, 5):
        for dx in np.arange(-2.0, 2.5, 0.5):
            for dy in np.arange(-2.0, 2.5, 0.5):
                fit = (s0 * (1 + ds), ox0 + dx, oy0 + dy)
                drawn = _draw(_to_pixels(centres, fit), radii * fit[0], ink.shape)
                score = (drawn & ink).sum() / (drawn | ink).sum()
                if score > best_score:
                    best, best_score = fit, score
    return best


def test_discs_of_the_final_frame_sit_at_their_places_and_radii(
    screenshot: np.ndarray, run_dir: Path
) -> None:
    info, frame = _final(run_dir)
    ink = _ink(_panel(screenshot))
    fit = _fit(ink, info, frame)
    centres, radii = _discs(info, frame)
    pixels, pixel_radii = _to_pixels(centres, fit), radii * fit[0]
    n_walls = len(info.walls_pos)
    assert pixel_radii[n_walls:].min() > 2 * TOLERANCE_PX  # particles big enough to tell
    drawn = _draw(pixels, pixel_radii, ink.shape)
    near = ndimage.binary_dilation(drawn, iterations=TOLERANCE_PX)
    inside = ndimage.binary_erosion(drawn, iterations=TOLERANCE_PX)
    # Ink close to the discs (the colour bar and its labels lie farther away) ...
    around = ndimage.binary_dilation(drawn, iterations=4 * TOLERANCE_PX)
    stray = ink & around & ~near
    missing = inside & ~ink
    assert stray.sum() <= 0.002 * drawn.sum(), f"{stray.sum()} px of ink off the discs"
    assert missing.sum() <= 0.002 * drawn.sum(), f"{missing.sum()} px of discs not drawn"
    # ... and each particle in its own colour at its centre (the viewer shades discs a bit).
    rows = np.clip(np.rint(pixels[n_walls:].imag).astype(int), 0, ink.shape[0] - 1)
    cols = np.clip(np.rint(pixels[n_walls:].real).astype(int), 0, ink.shape[1] - 1)
    seen = _panel(screenshot)[rows, cols].astype(int)
    want = colors.particle_colors(frame).astype(int)
    assert np.median(np.abs(seen - want).max(axis=1)) <= 40


def test_the_hopper_is_upright(screenshot: np.ndarray) -> None:
    ink = _ink(_panel(screenshot))
    columns = np.flatnonzero(ink.any(axis=0))
    gaps = np.flatnonzero(np.diff(columns) > 1)
    hopper = ink[:, columns[0] : (columns[gaps[0]] if len(gaps) else columns[-1]) + 1]
    rows = np.flatnonzero(hopper.any(axis=1))
    band = max(len(rows) // 10, 1)

    def width(part: np.ndarray) -> int:
        inked = np.flatnonzero(part.any(axis=0))
        return int(inked[-1] - inked[0])

    # The wedge opens upwards: on the screen its top is far wider than its outlet.
    top, bottom = hopper[rows[0] : rows[0] + band], hopper[rows[-1] - band : rows[-1] + 1]
    assert width(top) > 2 * width(bottom)


def test_the_plots_are_present(screenshot: np.ndarray, run_dir: Path) -> None:
    names = list(next(read_record(run_dir / "run.mcap").statistics()).values)
    right = screenshot[:, WIDTH // 2 :].astype(int)
    for k, name in enumerate(names):
        color = rl.SERIES_RGB[k % len(rl.SERIES_RGB)].astype(int)
        hits = int(np.sum(np.abs(right - color).max(axis=-1) <= 12))
        assert hits >= 30, f"no line of {name} in the plots ({hits} px of its colour)"
