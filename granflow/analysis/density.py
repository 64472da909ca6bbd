"""Local densities of a flow: the paper's box counts and a Gaussian coarse-graining.

Ristow & Herrmann (1994) count particle centres in square boxes of side 1.56 d0 and average
the counts over 100 consecutive steps. Here a *measure* (``BoxGrid`` or ``GaussianField``) turns
one frame of positions into a field, and ``WindowMean`` averages consecutive fields over windows
of ``n_avg`` frames, emitted every ``stride`` frames. ``DensityAccumulator`` joins the two so a
live run can feed frames one at a time; ``box_density`` and friends take a whole sequence.

Frames must be consecutive at a fixed interval; ``n_avg`` and ``stride`` count frames, so with
frames recorded every k steps, the paper's 100 steps are ``n_avg = 100 // k``. Positions are
complex (x + iy, in d0) or real ``(N, 2)``; non-finite positions (empty slots) are ignored.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from scipy.spatial import cKDTree

BOX = 1.56
"""Box side used by Ristow & Herrmann (1994), in d0."""
N_AVG = 100
"""Number of consecutive steps the paper averages its box counts over."""


def as_complex(positions: np.ndarray) -> np.ndarray:
    """Positions as a flat complex array, from complex ``(N,)`` or real ``(N, 2)`` input."""
    p = np.asarray(positions)
    if np.iscomplexobj(p):
        return p.ravel()
    if p.ndim == 2 and p.shape[1] == 2:
        return p[:, 0] + 1j * p[:, 1]
    if p.size == 0:
        return np.empty(0, np.complex128)
    raise ValueError(f"positions must be complex (N,) or real (N, 2), got shape {p.shape}")


class Measure(Protocol):
    """Turns one frame (positions, optional diameters) into a density field."""

    def __call__(self, positions: np.ndarray, diameters: np.ndarray | None = None) -> np.ndarray:
        """The field of one frame."""
        ...


# -- the paper's boxes ---------------------------------------------------------------------
@dataclass(frozen=True)
class BoxGrid:
    """A grid of ``ny`` x ``nx`` square boxes of side ``box``, lower-left corner (x0, y0).

    Boxes are half-open, [x0 + i box, x0 + (i + 1) box); fields have shape (ny, nx), row 0 lowest.
    """

    x0: float
    y0: float
    nx: int
    ny: int
    box: float = BOX

    def __post_init__(self) -> None:
        if self.nx < 1 or self.ny < 1 or not self.box > 0:
            raise ValueError(f"need nx, ny >= 1 and box > 0, got {self.nx}, {self.ny}, {self.box}")

    @classmethod
    def probe(cls, centre: complex = 6j, box: float = BOX) -> BoxGrid:
        """One box centred at ``centre`` (default: on the axis, 6 d0 above the outlet, Fig. 3)."""
        c = complex(centre)
        return cls(c.real - box / 2, c.imag - box / 2, 1, 1, box)

    @classmethod
    def axis(cls, y_lo: float, y_hi: float, box: float = BOX, x: float = 0.0) -> BoxGrid:
        """A column of boxes centred on x (the hopper axis) from y_lo up to y_hi (Fig. 2)."""
        ny = int(np.floor((y_hi - y_lo) / box + 1e-9))
        return cls(x - box / 2, y_lo, 1, ny, box)

    @classmethod
    def covering(
        cls, x_lo: float, x_hi: float, y_lo: float, y_hi: float, box: float = BOX
    ) -> BoxGrid:
        """Boxes covering a rectangle, one column centred on the axis x = 0, rows from y_lo."""
        reach = max(abs(x_lo), abs(x_hi))
        half = int(np.ceil(max(reach - box / 2, 0.0) / box - 1e-9))
        ny = int(np.ceil((y_hi - y_lo) / box - 1e-9))
        return cls(-(half + 0.5) * box, y_lo, 2 * half + 1, max(ny, 1), box)

    @property
    def shape(self) -> tuple[int, int]:
        """Field shape (ny, nx)."""
        return (self.ny, self.nx)

    @property
    def area(self) -> float:
        """Area of one box, in d0^2."""
        return self.box**2

    @property
    def x_centres(self) -> np.ndarray:
        """x of the box centres, (nx,)."""
        return self.x0 + self.box * (np.arange(self.nx) + 0.5)

    @property
    def y_centres(self) -> np.ndarray:
        """y of the box centres, (ny,)."""
        return self.y0 + self.box * (np.arange(self.ny) + 0.5)

    @property
    def centres(self) -> np.ndarray:
        """Box centres as complex numbers, (ny, nx)."""
        return self.x_centres[None, :] + 1j * self.y_centres[:, None]

    def counts(
        self,
        positions: np.ndarray,
        frame: np.ndarray | None = None,
        n_frames: int | None = None,
    ) -> np.ndarray:
        """Particle centres per box: (ny, nx), or (n_frames, ny, nx) with ``frame`` labels.

        With ``frame`` (one frame index per position) many frames are counted in one pass.
        """
        p = as_complex(positions)
        fx = np.subtract(p.real, self.x0)
        fx /= self.box
        np.floor(fx, out=fx)
        fy = np.subtract(p.imag, self.y0)
        fy /= self.box
        np.floor(fy, out=fy)
        ok = fx >= 0  # NaN compares False
        ok &= fx < self.nx
        ok &= fy >= 0
        ok &= fy < self.ny
        fy *= self.nx
        fy += fx  # the box's flat index, exact where ok
        size = self.nx * self.ny
        frames = 1
        if frame is not None:
            if n_frames is None:
                raise ValueError("counts over labelled frames needs n_frames")
            f = np.asarray(frame, np.intp).ravel()
            if f.size and (f.min() < 0 or f.max() >= n_frames):
                raise ValueError("frame labels must lie in [0, n_frames)")
            fy += f * size
            frames = n_frames
        # the centres in no box go to one bin past the end, with no selection to make
        flat = np.where(ok, fy, frames * size).astype(np.intp)
        counts = np.bincount(flat, minlength=frames * size + 1)[:-1]
        return counts.reshape(self.shape if frame is None else (frames, *self.shape))

    def bounds(self) -> tuple[complex, complex]:
        """The lower-left and upper-right corners of the boxes together."""
        lo = complex(self.x0, self.y0)
        return lo, lo + complex(self.nx * self.box, self.ny * self.box)

    def __call__(self, positions: np.ndarray, diameters: np.ndarray | None = None) -> np.ndarray:
        """The box counts of one frame (diameters are not used: the paper counts centres)."""
        return self.counts(positions)


# -- a modern alternative: Gaussian coarse-graining -----------------------------------------
class GaussianField:
    """Area fraction phi(r) = sum_j (pi d_j^2 / 4) G_sigma(r - r_j) at fixed points.

    G is the normalised 2D Gaussian of width ``sigma``, cut at ``cutoff`` sigma and renormalised
    so that the field integrates to the total particle area. Near walls the field is diluted
    over the kernel's width (no image correction).
    """

    def __init__(self, points: np.ndarray, sigma: float, cutoff: float = 4.0) -> None:
        if not sigma > 0 or not cutoff > 0:
            raise ValueError("sigma and cutoff must be positive")
        pts = np.asarray(points, np.complex128)
        self.shape = pts.shape
        self.points = pts
        self.sigma = float(sigma)
        self.cutoff = float(cutoff)
        flat = pts.ravel()
        self._tree = cKDTree(np.column_stack((flat.real, flat.imag)))
        mass_kept = 1.0 - np.exp(-0.5 * self.cutoff**2)
        self._norm = 1.0 / (2.0 * np.pi * self.sigma**2 * mass_kept)

    @classmethod
    def on_grid(cls, grid: BoxGrid, sigma: float, cutoff: float = 4.0) -> GaussianField:
        """The field at the centres of a ``BoxGrid``, for side-by-side comparison with boxes."""
        return cls(grid.centres, sigma, cutoff)

    def smooth(self, positions: np.ndarray, weights: np.ndarray | float = 1.0) -> np.ndarray:
        """sum_j w_j G_sigma(r - r_j) at the points (weights 1 give a number density per d0^2)."""
        p = as_complex(positions)
        w = np.broadcast_to(np.asarray(weights, float), p.shape)
        ok = np.isfinite(p)
        p, w = p[ok], w[ok]
        out: np.ndarray = np.zeros(self.points.size)
        if p.size:
            tree = cKDTree(np.column_stack((p.real, p.imag)))
            pairs = self._tree.sparse_distance_matrix(
                tree, self.cutoff * self.sigma, output_type="ndarray"
            )
            kernel = np.exp(-0.5 * (pairs["v"] / self.sigma) ** 2) * self._norm
            out = np.bincount(pairs["i"], weights=w[pairs["j"]] * kernel, minlength=out.size)
        return out.reshape(self.shape)

    def __call__(self, positions: np.ndarray, diameters: np.ndarray | None = None) -> np.ndarray:
        """Area fraction at the points for one frame (diameters default to d0 = 1)."""
        d = 1.0 if diameters is None else np.asarray(diameters, float).ravel()
        return self.smooth(positions, 0.25 * np.pi * np.square(d))


# -- averaging over windows of frames -------------------------------------------------------
@dataclass(frozen=True)
class AxisColumn:
    """The paper's column of boxes on the hopper axis: boxes of side ``box`` from just above
    the outlet up to ``top``, one of them (``probe_row``) centred ``probe_height`` above the
    outlet (the probe of Fig. 3). The one definition that the density observer, the analysis
    of recorded frames and the figures all use."""

    box: float = BOX
    probe_height: float = 6.0
    top: float = 60.0

    @classmethod
    def of_scene(cls, scene: dict[str, Any]) -> AxisColumn:
        """The column a scene's ``[observers.density]`` table sets (the paper's without one)."""
        table = scene.get("observers", {}).get("density", {})
        keys = ("box", "probe_height", "top")
        return cls(**{k: float(table[k]) for k in keys if k in table})

    @property
    def probe_row(self) -> int:
        """Index of the probe box, counted from the lowest box."""
        return int(np.floor((self.probe_height - self.box / 2) / self.box))

    def grid(self) -> BoxGrid:
        """The boxes, lowest first."""
        y_lo = self.probe_height - self.box / 2 - self.probe_row * self.box
        return BoxGrid.axis(y_lo, self.top, self.box)

    def heights(self, n: int) -> np.ndarray:
        """Centre heights of the ``n`` lowest boxes."""
        return self.probe_height + self.box * (np.arange(n) - self.probe_row)


class WindowMean:
    """Means of fields over windows of ``n_avg`` consecutive frames, one every ``stride`` frames.

    ``stride = n_avg`` (default) gives back-to-back block means; ``stride = 1`` a running mean.
    Integer fields (counts) are averaged exactly.
    """

    def __init__(self, n_avg: int = N_AVG, stride: int | None = None) -> None:
        self.n_avg = int(n_avg)
        self.stride = self.n_avg if stride is None else int(stride)
        if self.n_avg < 1 or self.stride < 1:
            raise ValueError("n_avg and stride must be >= 1")
        self._buf: np.ndarray | None = None  # ring of the last n_avg fields, slot = index % n_avg
        self._total: np.ndarray = np.zeros(0)  # the ring's running sum, made with it
        self.n_seen = 0
        self._means: list[np.ndarray] = []
        self._ends: list[int] = []

    def _ring(self, shape: tuple[int, ...]) -> np.ndarray:
        """The ring, made with its running sum at the first field (of that field's shape)."""
        if self._buf is None:
            self._buf = np.zeros((self.n_avg, *shape))
            self._total = np.zeros(shape)
        return self._buf

    def _due(self, index: np.ndarray | int) -> np.ndarray | bool:
        """Whether a window ends at frame ``index``."""
        k = np.asarray(index) + 1 - self.n_avg
        due: np.ndarray | bool = (k >= 0) & (k % self.stride == 0)
        return due

    def until_window_end(self) -> int:
        """How many more frames until a window ends (1: the next frame ends one)."""
        first = self.n_avg - 1  # the frame index the first window ends at
        later = -(-max(self.n_seen - first, 0) // self.stride)  # windows ended before n_seen
        return first + later * self.stride - self.n_seen + 1

    def add(self, value: np.ndarray) -> np.ndarray | None:
        """Add the next frame's field; returns the window mean if a window ends here."""
        v = np.asarray(value, float)
        buf = self._ring(v.shape)
        slot = self.n_seen % self.n_avg
        self._total += v - buf[slot]
        buf[slot] = v
        if slot == self.n_avg - 1:
            self._total = buf.sum(axis=0)  # keeps a float running sum from drifting
        index = self.n_seen
        self.n_seen += 1
        if not self._due(index):
            return None
        mean = self._total / self.n_avg
        self._means.append(mean)
        self._ends.append(index)
        return mean

    def extend(self, values: np.ndarray) -> np.ndarray:
        """Add consecutive fields ``(n, ...)`` in one pass; returns the means they complete."""
        v = np.asarray(values, float)
        buf = self._ring(v.shape[1:])
        n = len(v)
        if n == 0:
            return np.empty((0, *buf.shape[1:]))
        if n == self.n_avg == self.stride and self.n_seen % n == 0:
            return self._whole_window(v)
        h = min(self.n_seen, self.n_avg)
        g0 = self.n_seen - h  # frame index of chain[0]
        history = buf[(g0 + np.arange(h)) % self.n_avg]
        chain = np.concatenate((history, v))
        cums = np.concatenate((np.zeros((1, *v.shape[1:])), np.cumsum(chain, axis=0)))
        new = np.arange(self.n_seen, self.n_seen + n)
        ends = new[self._due(new)]
        pos = ends - g0 + 1
        means: np.ndarray = (cums[pos] - cums[pos - self.n_avg]) / self.n_avg
        m = min(len(chain), self.n_avg)
        buf[(g0 + len(chain) - m + np.arange(m)) % self.n_avg] = chain[-m:]
        self.n_seen += n
        self._total = buf.sum(axis=0)
        self._means.extend(means)
        self._ends.extend(ends.tolist())
        return means

    def _whole_window(self, values: np.ndarray) -> np.ndarray:
        """``extend`` by exactly the next back-to-back window: the ring becomes it, and its
        mean is the one ``add`` gives at the window's last frame."""
        assert self._buf is not None
        self._buf[:] = values
        self._total = self._buf.sum(axis=0)
        mean = self._total / self.n_avg
        self.n_seen += self.n_avg
        self._means.append(mean)
        self._ends.append(self.n_seen - 1)
        return mean[None]

    def checkpoint_state(self) -> dict[str, Any]:
        """What it has seen, for a checkpoint: the count of fields and the windows' ends,
        and (once it has a field) the ring of the last ``n_avg`` fields, its running sum and
        the means so far, as arrays."""
        state: dict[str, Any] = {"n_seen": self.n_seen, "ends": list(self._ends)}
        if self._buf is not None:
            state |= {"buf": self._buf.copy(), "total": self._total.copy(), "means": self.means}
        return state

    def restore_state(self, saved: dict[str, Any]) -> None:
        """Inverse of ``checkpoint_state``, on a window of the same ``n_avg`` and ``stride``."""
        self.n_seen = int(saved["n_seen"])
        self._ends = [int(end) for end in saved["ends"]]
        if "buf" in saved:
            self._buf = np.array(saved["buf"], float)
            self._total = np.array(saved["total"], float)
            self._means = list(np.array(saved["means"], float))

    @property
    def means(self) -> np.ndarray:
        """All window means so far, (n_windows, ...)."""
        shape = () if self._buf is None else self._buf.shape[1:]
        return np.array(self._means) if self._means else np.empty((0, *shape))

    @property
    def centres(self) -> np.ndarray:
        """Frame index at the centre of each window (its last frame minus (n_avg - 1) / 2)."""
        return np.asarray(self._ends, float) - 0.5 * (self.n_avg - 1)


@dataclass(frozen=True)
class DensitySeries:
    """Window-averaged density fields: ``values`` ``(n_windows, *field_shape)`` at ``frames``."""

    values: np.ndarray
    frames: np.ndarray
    n_avg: int
    stride: int
    unit: str
    box_area: float | None = None

    @property
    def per_area(self) -> np.ndarray:
        """Box density per unit area (particles per d0^2)."""
        if self.box_area is None:
            raise ValueError(f"values are already a field ({self.unit}), not counts per box")
        return self.values / self.box_area

    def times(self, frame_dt: float, t0: float = 0.0) -> np.ndarray:
        """Time of each window's centre, given the frame interval (and the time of frame 0)."""
        return t0 + self.frames * frame_dt

    def sample_interval(self, frame_dt: float) -> float:
        """Interval between successive windows, the dt of the series for a spectrum."""
        return self.stride * frame_dt

    def probe(self) -> np.ndarray:
        """The series of a single box or point, (n_windows,)."""
        if int(np.prod(self.values.shape[1:])) != 1:
            raise ValueError(f"probe() needs a one-box field, got {self.values.shape[1:]}")
        return self.values.reshape(len(self.values))

    def space_time(self) -> np.ndarray:
        """A one-column field as (ny, n_windows): height up, time across, as in Fig. 2."""
        if self.values.ndim != 3 or self.values.shape[2] != 1:
            raise ValueError(f"space_time() needs an (ny, 1) field, got {self.values.shape[1:]}")
        return self.values[:, :, 0].T


class DensityAccumulator:
    """Feeds frames one at a time through a measure and a ``WindowMean`` (for live runs)."""

    def __init__(self, measure: Measure, n_avg: int = N_AVG, stride: int | None = None) -> None:
        self.measure = measure
        self.window = WindowMean(n_avg, stride)

    def add(self, positions: np.ndarray, diameters: np.ndarray | None = None) -> np.ndarray | None:
        """Measure one frame; returns the window mean when a window ends at this frame."""
        return self.window.add(self.measure(positions, diameters))

    def extend(
        self, frames: Iterable[np.ndarray], diameters: Iterable[np.ndarray] | None = None
    ) -> None:
        """Add many frames (and optionally their diameters) in order."""
        if diameters is None:
            for positions in frames:
                self.add(positions)
        else:
            for positions, diam in zip(frames, diameters, strict=True):
                self.add(positions, diam)

    def result(self) -> DensitySeries:
        """The completed windows so far."""
        box = self.measure if isinstance(self.measure, BoxGrid) else None
        if box is not None:
            unit = "particles per box"
        elif isinstance(self.measure, GaussianField):
            unit = "area fraction"
        else:
            unit = "field"
        return DensitySeries(
            values=self.window.means,
            frames=self.window.centres,
            n_avg=self.window.n_avg,
            stride=self.window.stride,
            unit=unit,
            box_area=None if box is None else box.area,
        )


# -- whole sequences at once -----------------------------------------------------------------
def box_density(
    frames: Iterable[np.ndarray], grid: BoxGrid, n_avg: int = N_AVG, stride: int | None = None
) -> DensitySeries:
    """The paper's density: centres per box of ``grid``, averaged over ``n_avg`` frames."""
    acc = DensityAccumulator(grid, n_avg, stride)
    acc.extend(frames)
    return acc.result()


def probe_density(
    frames: Iterable[np.ndarray],
    centre: complex = 6j,
    box: float = BOX,
    n_avg: int = N_AVG,
    stride: int | None = None,
) -> DensitySeries:
    """Density series of one box (default 6 d0 above the outlet, Fig. 3a); ``.probe()`` is 1D."""
    return box_density(frames, BoxGrid.probe(centre, box), n_avg, stride)


def axis_density(
    frames: Iterable[np.ndarray],
    y_lo: float,
    y_hi: float,
    box: float = BOX,
    n_avg: int = N_AVG,
    stride: int | None = None,
    x: float = 0.0,
) -> DensitySeries:
    """Space-time density along the hopper axis (Fig. 2); ``.space_time()`` is (ny, n_windows)."""
    return box_density(frames, BoxGrid.axis(y_lo, y_hi, box, x), n_avg, stride)


def coarse_grained_density(
    frames: Iterable[np.ndarray],
    field: GaussianField,
    diameters: Iterable[np.ndarray] | None = None,
    n_avg: int = N_AVG,
    stride: int | None = None,
) -> DensitySeries:
    """Gaussian coarse-grained area fraction, averaged over ``n_avg`` frames like the boxes."""
    acc = DensityAccumulator(field, n_avg, stride)
    acc.extend(frames, diameters)
    return acc.result()
