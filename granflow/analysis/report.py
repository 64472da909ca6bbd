"""``granflow analyze``: the paper's measurements from a run record alone.

A record is a ``granflow.record.model.Record``: an MCAP file read back, or a
``MemoryRecord`` of a live run.
The paper's density needs every step of a 100-step window; a run with the ``density``
observer publishes exactly that, and without it the density is computed from the recorded
frames, which samples each window more coarsely (said in the result).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..record.jsonable import jsonable
from ..record.model import Frame, Record, Statistics
from .axis_waves import axis_waves
from .beverloo import RHO, K, coefficient
from .clogging import AVALANCHE, avalanche_results
from .density import BOX, AxisColumn, WindowMean
from .discharge import discharge_rate, flow_state
from .spectrum import (
    band_bins,
    band_edge_error,
    crossing_rate,
    cutoffs,
    fit_slope,
    high_band,
    loglog_curvature,
    measurable,
    power_spectrum,
    propose_band,
    shot_noise_spectrum,
)
from .stagnant import stagnant_ids
from .steady import steady_window


@dataclass
class Analysis:
    """Everything ``analysis.json`` holds, plus the arrays the figures need."""

    results: dict[str, Any] = field(default_factory=dict)
    arrays: dict[str, np.ndarray] = field(default_factory=dict)


def _density(
    record: Record, frames: list[Frame], dt: float, column: AxisColumn
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Probe series and space-time column: published windows if any, else from frames."""
    published = record.measurements("density")
    if published:
        t = np.array([m["t"] for m in published])
        axis = np.array([m["axis"] for m in published])
        probe = np.array([m["probe"] for m in published])
        return {"density_source": "density observer (every step of each window)"}, {
            "density_t": t,
            "density_axis": axis,
            "density_probe": probe,
        }
    if len(frames) < 2:
        return {"density_source": "none"}, {}
    frame_dt = frames[1].t - frames[0].t
    per_window = max(1, round(100 * dt / frame_dt))
    grid = column.grid()
    window = WindowMean(per_window)
    for frame in frames:
        window.add(grid.counts(frame.pos))
    axis = window.means[:, :, 0] if len(window.means) else np.empty((0, grid.ny))
    t = frames[0].t + window.centres * frame_dt
    source = f"recorded frames ({per_window} per 100-step window)"
    return {"density_source": source}, {
        "density_t": t,
        "density_axis": axis,
        "density_probe": axis[:, column.probe_row] if len(axis) else axis,
    }


def _probe_speeds(frames: list[Frame], column: AxisColumn) -> np.ndarray:
    """Speeds of the particles around the probe box (6 d0 above the outlet), every frame."""
    centre = 1j * column.probe_height
    speeds = [np.abs(f.vel[np.abs(f.pos - centre) < 2 * column.box]) for f in frames]
    return np.concatenate(speeds) if speeds else np.empty(0)


def _axis_flow(frames: list[Frame], window: list[float]) -> float:
    """Mean vertical velocity of the particles on the axis below 14 d0, in the window."""
    vy = [
        f.vel.imag[(np.abs(f.pos.real) < BOX / 2) & (f.pos.imag > 0) & (f.pos.imag < 14.0)]
        for f in frames
        if window[0] <= f.t <= window[1]
    ]
    joined = np.concatenate(vy) if vy else np.empty(0)
    return float(joined.mean()) if joined.size else float("nan")


def _spectrum(
    t: np.ndarray, probe: np.ndarray, speeds: np.ndarray, n_avg_steps: int, dt: float, seed: int
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The probe's spectrum: a slope only on a band below the cut-offs at least a decade and
    20 bins wide (else why not), its error from the bins and from moving the band's edges;
    above the transit frequency the data's slope beside the null model's."""
    out: dict[str, Any] = {"spectrum_slope": None, "spectrum_slope_err": None}
    if len(probe) < 64:
        out["spectrum_note"] = f"{len(probe)} density windows: too short for a spectrum"
        return out, {}
    step = float(np.median(np.diff(t)))
    spec = power_spectrum(probe, step, n_segments=4)
    arrays = {"spectrum_f": spec.freq, "spectrum_p": spec.power}
    out["spectrum_segments"] = 4
    out["spectrum_duration_s"] = float(len(probe) * step)
    if not np.any(spec.power > 0):  # a wide flat hopper can drain below the probe's box
        out["spectrum_note"] = f"the probe's density never varies over the window ({probe[0]:g})"
        return out, arrays
    mean = float(np.mean(probe))
    speed = float(speeds.mean()) if speeds.size else float("nan")
    null = None
    moving = speeds[speeds > 0.1 * np.median(speeds)] if speeds.size else speeds
    if moving.size and mean > 0:  # a particle at rest in the box is no crossing
        null = shot_noise_spectrum(
            crossing_rate(mean, moving),
            moving,
            int(len(probe) * step / dt),
            dt,
            n_avg=n_avg_steps,
            stride=max(1, round(step / dt)),
            seed=seed,
        )
        arrays["null_f"], arrays["null_p"] = null.freq, null.power
        null_var = float(np.sum(null.power) * null.df)
        data_var = float(np.sum(spec.power) * spec.df)
        out["null_variance_ratio"] = null_var / data_var if data_var > 0 else None
    f_avg, f_cross = cutoffs(n_avg_steps, dt, speed if speed > 0 else 1.0)
    out["spectrum_cutoffs_hz"] = {"averaging": f_avg, "box_crossing": f_cross}
    try:
        band = propose_band(spec, n_avg_steps, dt, speed if speed > 0 else 1.0)
    except ValueError as exc:
        out["spectrum_note"] = str(exc)
        band = None
    if band is not None:
        out.update(
            spectrum_band_hz=[band.f_lo, band.f_hi],
            spectrum_band_bins=band_bins(spec, band.f_lo, band.f_hi),
            spectrum_band_decades=band.decades,
        )
        why_not = measurable(spec, band)
        if why_not is not None:
            out["spectrum_note"] = why_not
        else:
            fit = fit_slope(spec, band.f_lo, band.f_hi)
            out.update(
                spectrum_slope=fit.slope,
                spectrum_slope_err=fit.stderr,
                spectrum_slope_band_err=band_edge_error(spec, band),
            )
            arrays["fit"] = np.array([fit.slope, fit.intercept, band.f_lo, band.f_hi])
        high = high_band(spec, band)
        if high is not None:
            data_high = fit_slope(spec, *high)
            out.update(
                high_band_hz=list(high),
                high_band_slope=data_high.slope,
                high_band_slope_err=data_high.stderr,
            )
            if null is not None:
                null_high = fit_slope(null, *high)
                out.update(
                    null_high_band_slope=null_high.slope,
                    null_high_band_slope_err=null_high.stderr,
                )
    # the paper's way, for comparison: one line over the whole spectrum
    whole = fit_slope(spec, spec.freq[0], spec.freq[-1])
    out["spectrum_slope_all_bins"] = whole.slope
    curved = loglog_curvature(spec)  # smooth walls' "upwards curved slope"
    if curved is not None:
        out.update(
            spectrum_curvature=curved.c,
            spectrum_curvature_err=curved.stderr,
            spectrum_curvature_band_hz=[curved.f_lo, curved.f_hi],
        )
    return out, arrays


def analyze(record: Record) -> Analysis:
    """The paper's measurements from ``record``: discharge, density, spectrum, stagnation."""
    info = record.info
    scene = info.scene
    dt = float(scene["scene"]["dt"])
    frames = list(record.frames())
    events = list(record.events())
    stats: list[Statistics] = list(record.statistics())
    result = Analysis()
    r = result.results
    r["scene"] = scene["scene"].get("name")
    r["run_id"] = info.run_id
    r["frames"] = len(frames)

    times, counts = [], []
    for e in events:
        if e["type"] == "discharged":
            times.append(e["t"])
            counts.append(len(e["ids"]))
    times_a, counts_a = np.array(times), np.array(counts)
    result.arrays["outflow_t"] = times_a
    result.arrays["outflow_n"] = np.cumsum(counts_a) if len(counts_a) else counts_a
    r["particles_discharged"] = int(counts_a.sum()) if len(counts_a) else 0
    refilled = any(e["type"] == "inserted" for e in events)
    fill = int(scene.get("particles", {}).get("count", 0))
    state = steady_window(times_a, counts_a, fill=None if refilled else fill)
    r["steady"] = state.to_dict()
    r["steady_window_s"] = state.window  # every measure of the steady flow uses it
    r["discharge_rate"] = r["discharge_rate_err"] = None
    if state.t_start is not None and state.t_end is not None:
        fit = discharge_rate(times_a, state.t_start, state.t_end, counts_a)
        r.update(discharge_rate=fit.rate, discharge_rate_err=fit.stderr)
        hopper = scene.get("hopper")
        g = float(scene["scene"].get("gravity", 10.0))
        C = None if hopper is None else coefficient(fit.rate, hopper["outlet"], RHO, g)
        if C is not None:
            r["beverloo_C"] = C
            r["beverloo_assumed"] = {"k": K, "rho_per_d0_squared": RHO}
    r["clogs"] = sum(1 for e in events if e["type"] == "clog_started")
    if any(e["type"] == AVALANCHE for e in events):
        scalars, arrays = avalanche_results(events, frames)
        r.update(scalars)
        result.arrays.update(arrays)
    r["particles_remaining"] = (
        int(stats[-1].values["particles"]) if stats else (len(frames[-1].ids) if frames else 0)
    )
    ends = [e["t"] for e in events] + [x.t for x in stats[-1:]] + [f.t for f in frames[-1:]]
    t_end = max(ends, default=0.0)
    flow = flow_state(events, t_end, r["particles_remaining"])
    r.update(
        last_discharge_s=flow.last_discharge_s,
        flowing_at_end=flow.flowing_at_end,
        jammed_at_s=flow.jammed_at_s,
    )

    window = min(2.0, 0.25 * (frames[-1].t - frames[0].t)) if len(frames) > 1 else 0.0
    stagnant = stagnant_ids(frames, window) if window > 0 else np.empty(0)
    r["stagnant_particles"] = int(len(stagnant))
    result.arrays["stagnant_ids"] = np.asarray(stagnant, np.int64)
    r["stagnant_window_s"] = window

    column = AxisColumn.of_scene(scene)
    density_info, density_arrays = _density(record, frames, dt, column)
    observed = density_info["density_source"].startswith("density observer")
    if not observed:
        r["measurement_warning"] = (
            "the record has no density observer: densities come from "
            f"{density_info['density_source']}, not the paper's 100-step means, and no "
            "spectrum slope is reported from them"
        )
    if "density_axis" in density_arrays:
        density_arrays["density_heights"] = column.heights(density_arrays["density_axis"].shape[1])
    r.update(density_info)
    result.arrays.update(density_arrays)
    steady_window_s = state.window or [math.inf, -math.inf]  # none: nothing is steady
    t_density = density_arrays.get("density_t", np.empty(0))
    steady = (t_density >= steady_window_s[0]) & (t_density <= steady_window_s[1])
    probe = density_arrays.get("density_probe", np.empty(0))
    if steady.any():
        r["density_probe_mean"] = float(np.mean(probe[steady]))
        r["density_probe_var"] = float(np.var(probe[steady]))
    axis = density_arrays.get("density_axis", np.empty((0, 0)))
    steady_frames = [f for f in frames if steady_window_s[0] <= f.t <= steady_window_s[1]]
    axis_flow = _axis_flow(frames, steady_window_s)  # < 0: down; NaN without steady frames
    r["axis_flow_speed"] = axis_flow if math.isfinite(axis_flow) else None
    if steady.sum() > 64 and axis.shape[1] >= 9:
        wave_info, wave_arrays = axis_waves(t_density[steady], axis[steady], steady_frames, column)
        r.update(wave_info)
        result.arrays.update(wave_arrays)
    speeds = _probe_speeds(steady_frames, column)
    r["probe_speed"] = float(speeds.mean()) if speeds.size else None  # none without a steady flow
    # the probe's own window (n_avg steps) sets the averaging cut-off; frames stand in for 100
    n_avg = (
        int(scene.get("observers", {}).get("density", {}).get("n_avg", 100)) if observed else 100
    )
    spec_info, spec_arrays = _spectrum(
        t_density[steady],
        probe[steady] if len(probe) else probe,
        speeds,
        n_avg,
        dt,
        int(scene["scene"].get("seed", 0)),
    )
    if not observed and spec_info.get("spectrum_slope") is not None:
        spec_info.update(
            spectrum_slope=None,
            spectrum_slope_err=None,
            spectrum_note="no slope from recorded frames: run with the density observer",
        )
    if state.reason is not None:
        spec_info["spectrum_note"] = f"no steady state: {state.reason}"
    r.update(spec_info)
    result.arrays.update(spec_arrays)
    if frames:
        picks = np.unique(np.linspace(0, len(frames) - 1, 4).round().astype(int))
        for k, index in enumerate(picks):
            f = frames[index]
            result.arrays[f"snap{k}_pos"] = f.pos
            result.arrays[f"snap{k}_diam"] = f.diam
            result.arrays[f"snap{k}_ids"] = f.ids
            result.arrays[f"snap{k}_step"] = np.array(f.step)
    result.arrays["walls_pos"] = info.walls_pos
    result.arrays["walls_diam"] = info.walls_diam
    return result


def write(analysis: Analysis, out_dir: Path) -> list[Path]:
    """``analysis.json`` and the figures (figures need matplotlib; skipped without it)."""
    from ..io import write_json

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = [out_dir / "analysis.json"]
    write_json(written[0], jsonable(analysis.results))
    try:
        from ..plotting.analysis import analysis_figures
    except ImportError:
        return written
    return written + analysis_figures(analysis, out_dir)
