"""The analysis figures (needs matplotlib): snapshots, space-time density, probe series,
spectrum with its fit and the shot-noise null model, outflow curve."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ..analysis.spectrum import PAPER_SLOPE
from .base import hopper_panel, pyplot

if TYPE_CHECKING:
    from matplotlib.figure import Figure

plt = pyplot()


class AnalysisLike(Protocol):
    """What the figures read of an analysis (``granflow.analysis.report.Analysis``)."""

    results: dict[str, Any]
    arrays: dict[str, np.ndarray]


def _hole_lines(ax: Any, a: dict[str, np.ndarray], span: np.ndarray) -> None:
    """Each hole found (``granflow.analysis.holes``) in the time ``span`` as its line."""
    if "holes_time" not in a:
        return
    limits = ax.get_xlim(), ax.get_ylim()
    for t, h, lo, hi, u in zip(
        a["holes_time"],
        a["holes_height"],
        a["holes_bottom"],
        a["holes_top"],
        a["holes_lab_speed"],
        strict=True,
    ):
        if span[0] <= t <= span[1] and np.isfinite(u):
            ends = np.array([lo, hi])
            ax.plot(t + (ends - h) / u, ends, color="tab:red", lw=1.2)
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])


def analysis_figures(analysis: AnalysisLike, out_dir: Path) -> list[Path]:
    """Write the PNG figures of ``analysis`` into ``out_dir``; returns their paths."""
    a, r = analysis.arrays, analysis.results
    written: list[Path] = []

    def save(fig: Figure, name: str) -> None:
        path = Path(out_dir) / name
        fig.tight_layout()
        if r.get("measurement_warning"):  # on every figure, not only in the JSON
            fig.text(
                0.005,
                0.005,
                "density from recorded frames, not the density observer",
                fontsize=7,
                color="firebrick",
            )
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    snaps = sorted(k[4:-4] for k in a if k.startswith("snap") and k.endswith("_pos"))
    if snaps:
        walls = a["walls_pos"]
        x_extent = np.abs(walls.real).max(initial=10.0) + 1
        y_top = walls.imag.max(initial=10.0) + 1
        wide = 2 * x_extent > 2 * (y_top + 6)  # a flat hopper: panels one above the other
        shape, size = (
            ((len(snaps), 1), (10, 2.4 * len(snaps)))
            if wide
            else ((1, len(snaps)), (2.6 * len(snaps), 5))
        )
        fig, axes = plt.subplots(*shape, figsize=size, squeeze=False)
        for ax, k in zip(axes.ravel(), snaps, strict=True):
            pos, diam = a[f"snap{k}_pos"], a[f"snap{k}_diam"]
            still = np.isin(a[f"snap{k}_ids"], a.get("stagnant_ids", np.empty(0, np.int64)))
            layers = [  # stagnant ones (never moved again) in blue
                (pos[~still], diam[~still], "tab:orange"),
                (pos[still], diam[still], "tab:blue"),
            ]
            title = f"step {int(a[f'snap{k}_step']):,}"
            hopper_panel(ax, (walls, a["walls_diam"]), layers, (x_extent, -6, y_top), title)
        if len(a.get("stagnant_ids", [])):
            fig.suptitle(f"blue: the {len(a['stagnant_ids'])} stagnant particles", fontsize=9)
        save(fig, "snapshots.png")

    if len(a.get("density_axis", [])):
        t, axis = a["density_t"], a["density_axis"]
        height = a["density_heights"]
        start = (r.get("steady_window_s") or [t[0]])[0]
        zoom: np.ndarray = (t >= start + 1.0) & (t <= start + 5.0)  # four steady seconds
        fig, axes = plt.subplots(2, 1, figsize=(9, 5.6))
        for ax, sel, title in (
            (axes[0], slice(None), "whole run"),
            (axes[1], zoom, "four seconds of steady flow"),
        ):
            if not len(t[sel]):
                continue
            mesh = ax.pcolormesh(t[sel], height, axis[sel].T, cmap="gray", shading="nearest")
            fig.colorbar(mesh, ax=ax, label="particles per box")
            if sel is zoom and zoom.any():
                _hole_lines(ax, a, t[zoom][[0, -1]])
            ax.set_ylabel("height above outlet (d0)")
            ax.set_title(f"density along the axis (dark: low), {title}", fontsize=9)
        axes[1].set_xlabel("time (s)")
        save(fig, "space_time_density.png")
    if "axis_speed" in a:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        h = a["density_heights"]
        ax.errorbar(h, a["axis_speed"], yerr=a["axis_speed_sem"], fmt=".-", label="material")
        ax.errorbar(h, a["kinematic_speed"], yerr=a["kinematic_speed_sem"], fmt=".-", label="dq/dρ")
        if r.get("holes_bulk_top") is not None:
            ax.axvline(r["holes_bulk_top"], color="0.5", lw=0.7, ls=":", label="top of the bulk")
        ax.axhline(0.0, color="0.5", lw=0.7)
        ax.set_xlabel("height above outlet (d0)")
        ax.set_ylabel("speed on the axis (d0/s, > 0 up)")
        ax.set_title("the material's speed and the kinematic-wave speed", fontsize=9)
        ax.legend(fontsize=7)
        save(fig, "axis_speed.png")
        fig, ax = plt.subplots(figsize=(9, 2.8))
        ax.plot(t, a["density_probe"], lw=0.6)
        _mark_window(ax, r.get("steady_window_s"), "steady window")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("particles per box")
        ax.set_title("density 6 d0 above the outlet (100-step means)")
        save(fig, "probe_density.png")

    if "spectrum_f" in a and np.any(a["spectrum_p"] > 0):  # none of a probe that never varies
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
        f_data, p_data = a["spectrum_f"], a["spectrum_p"]
        ax.loglog(f_data, p_data, lw=0.8, label="measured")
        if "null_f" in a:
            ratio = r.get("null_variance_ratio")
            variance = f", variance {ratio:.2f} of the data's" if ratio else ""
            ax.loglog(
                a["null_f"], a["null_p"], lw=0.8, color="0.6", label=f"shot-noise null{variance}"
            )
        if "fit" in a:
            slope, intercept, lo, hi = a["fit"]
            f = np.geomspace(lo, hi, 20)
            err = r.get("spectrum_slope_err") or 0.0
            ax.loglog(
                f, 10**intercept * f**slope, "r", lw=2, label=f"slope {slope:.2f} ± {err:.2f}"
            )
        band = r.get("spectrum_band_hz")
        if band:
            ax.axvspan(*band, color="tab:red", alpha=0.08, label="band below the cut-offs")
        # the paper's slope, through the middle of the measured spectrum, for the eye
        mid = len(f_data) // 2
        ref = p_data[mid] * (f_data / f_data[mid]) ** PAPER_SLOPE[0]
        ax.loglog(f_data, ref, "k:", lw=0.8, label=f"the paper's slope {PAPER_SLOPE[0]}")
        cut = r.get("spectrum_cutoffs_hz") or {}
        for name, value in (
            ("box transit", cut.get("box_crossing")),
            ("100-step mean", cut.get("averaging")),
        ):
            if value:
                ax.axvline(value, color="0.4", ls="--", lw=0.7)
                ax.text(value, p_data.max(), f" {name}", fontsize=7, rotation=90, va="top")
        nyquist = f_data[-1]
        ax.axvline(nyquist, color="0.4", ls=":", lw=0.7)
        ax.text(nyquist, p_data.max(), " Nyquist", fontsize=7, rotation=90, va="top", ha="right")
        ax.set_ylim(p_data.min() / 10, p_data.max() * 10)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("power ((particles/box)² / Hz)")
        if r.get("spectrum_note"):
            ax.set_title(textwrap.fill(r["spectrum_note"], 95), fontsize=7)
        ax.legend(fontsize=7, loc="lower left")
        save(fig, "spectrum.png")

    if len(a.get("outflow_t", [])):
        fig, ax = plt.subplots(figsize=(5.5, 3.5))
        ax.step(a["outflow_t"], a["outflow_n"], where="post")
        if r.get("discharge_rate"):
            _mark_window(ax, r.get("steady_window_s"), "steady window")
            ax.set_title(f"steady rate {r['discharge_rate']:.1f} ± {r['discharge_rate_err']:.1f}/s")
            ax.legend(fontsize=7)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("particles discharged")
        save(fig, "outflow.png")
    return written


def _mark_window(ax: Any, window: list[float] | None, label: str) -> None:
    """Shade the time window a measurement used (an infinite end runs to the plot's edge)."""
    if window:
        lo, hi = window
        right = ax.get_xlim()[1] if not np.isfinite(hi) else hi
        ax.axvspan(lo, right, color="tab:green", alpha=0.1, label=label)
