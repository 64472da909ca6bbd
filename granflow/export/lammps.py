"""Export a built simulation to a LAMMPS input script and data file.

The export writes the scene exactly as granflow built it (the same wall discs, free particles,
diameters, masses and velocities) and translates the paper's force model into
``pair_style granular``:

- Hertz, F = Y xi^1.5: LAMMPS's ``hertz`` gives F = k_n sqrt(R_eff) xi^1.5, so
  k_n = Y / sqrt(R_eff) for each pair of atom types. Coefficients are per type, so free
  particles are binned by diameter (bins of equal width in log d) and each bin's k_n uses a
  representative diameter (the geometric midpoint of its members). Each atom keeps its exact
  diameter, so overlaps are exact; only the stiffness is approximate: the Hertz force of any
  pair is off by at most ``kn_tolerance`` (0.25 % by default; the bound actually reached is
  written into the script). Wall discs of each distinct diameter get a type of their own, and
  monodisperse particles one type, which are exact. A linear ``hooke`` spring needs no binning.
- Normal dashpot gamma m_eff v_n: ``damping mass_velocity`` with eta_n0 = gamma. As in
  granflow the total normal force may turn attractive; ``clip = true`` becomes
  ``limit_damping``.
- Viscous shear and the Cundall spring with the Coulomb cap: ``tangential linear_history``
  with k_t = k_s, x_gamma_t = gamma_s / gamma (LAMMPS scales tangential damping from the
  normal one) and mu_s = mu; both codes cap at mu |F_n| with F_n including the dashpot.
- Walls: ``fix freeze`` on the wall discs, so that LAMMPS takes m_eff as the free particle's
  mass (infinite wall mass), and no wall-wall neighbour pairs.
- No rotation: ``fix nve`` (velocity Verlet, positions and velocities only); angular
  velocities stay zero, so torques have no effect.
- Outlets: ``fix evaporate`` deletes the free particles below ``below`` every
  ``delete_every`` steps (the outlet's own ``every`` by default), and once more after the run.

Scenes that LAMMPS cannot express in this way raise ``SceneError``: exact line walls (also an
outlet gate), integrators other than velocity Verlet, sources other than the outlet, and force
laws without a LAMMPS equivalent. Observers are left out; they do not change the dynamics.
Contact history (the Cundall springs) is not exported, so export before the first step for a
start identical to granflow's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import __version__
from ..errors import SceneError

if TYPE_CHECKING:
    from ..simulation import Simulation

LAMMPS_UNITS = {"paper": "lj", "si": "si"}
DEFAULT_KN_TOLERANCE = 0.0025
_NO_CAP_MU = 1.0e30  # a viscous shear force that granflow never caps

_BUILTIN = "granflow_builtins"
_FORCES = {
    f"{_BUILTIN}.forces.{name}"
    for name in ("Hertz", "Hooke", "NormalDashpot", "ViscousShear", "Cundall")
}


def _qualname(obj: object) -> str:
    cls = type(obj)
    return f"{cls.__module__}.{cls.__name__}"


def _num(x: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(x))


@dataclass(frozen=True)
class AtomType:
    """One LAMMPS atom type: wall discs or free particles of (nearly) one diameter."""

    index: int
    kind: str  # "wall" or "free"
    diameter: float  # the representative diameter used for k_n
    d_min: float
    d_max: float
    count: int
    friction: bool


@dataclass
class LammpsTypes:
    """The atom types of an export and every atom's type.

    ``hertz_error`` bounds |F_lammps / F_granflow - 1| of the Hertz force over every pair
    of atoms (0 when all types are exact).
    """

    types: list[AtomType]
    wall_type: np.ndarray
    free_type: np.ndarray
    hertz_error: float


@dataclass(frozen=True)
class _Model:
    normal: str  # "hertz" or "hooke"
    stiffness: float  # Y or k
    gamma: float
    clip: bool
    gamma_s: float
    k_s: float | None  # None: no Cundall spring
    mu: float | None


@dataclass(frozen=True)
class _Outlet:
    below: float
    every: int


@dataclass(frozen=True)
class LammpsExportInfo:
    """What ``write_lammps`` wrote."""

    script: Path
    data: Path
    types: LammpsTypes
    steps: int


def _bin_diameters(diam: np.ndarray, width: float) -> list[np.ndarray]:
    """Member indices of each occupied bin of ``width`` in ln d (one bin per distinct
    diameter when ``width`` is 0), in order of increasing diameter."""
    if width > 0:
        log_d = np.log(diam)
        raw = np.floor((log_d - log_d.min()) / width).astype(np.int64)
        _, labels = np.unique(raw, return_inverse=True)
    else:
        _, labels = np.unique(diam, return_inverse=True)
    labels = labels.ravel()
    return [np.flatnonzero(labels == k) for k in range(int(labels.max()) + 1)]


def lammps_types(sim: Simulation, kn_tolerance: float = DEFAULT_KN_TOLERANCE) -> LammpsTypes:
    """Atom types for ``sim``: wall discs by (diameter, friction), free particles binned
    by diameter so that the Hertz force of every pair is within ``kn_tolerance``
    (relative) of granflow's. A group with at most 8 distinct diameters, or
    ``kn_tolerance = 0``, gets one exact type per diameter (LAMMPS then holds one
    coefficient set per pair of types: keep that for small scenes)."""
    if not kn_tolerance >= 0:
        raise SceneError("kn_tolerance", kn_tolerance, "must be >= 0")
    s = sim.state
    # |ln(F_lammps / F_granflow)| <= max |ln(d / d_rep)| / 2 <= width / 4
    width = 4.0 * math.log1p(kn_tolerance)
    types: list[AtomType] = []
    worst = 0.0

    def add(kind: str, diam: np.ndarray, friction: bool, out: np.ndarray, where: np.ndarray):
        """Bin ``diam`` (exact when it holds at most 8 sizes) into new types."""
        nonlocal worst
        exact = kn_tolerance == 0 or len(np.unique(diam)) <= 8
        for rows in _bin_diameters(diam, 0.0 if exact else width):
            d = diam[rows]
            rep = float(d[0]) if np.all(d == d[0]) else math.sqrt(float(d.min() * d.max()))
            worst = max(worst, float(np.abs(np.log(d / rep)).max()))
            index = len(types) + 1
            types.append(
                AtomType(index, kind, rep, float(d.min()), float(d.max()), len(d), friction)
            )
            out[where[rows]] = index

    wall_diam = np.asarray(s.diam_all[: s.n_walls], float)
    wall_friction = np.asarray(sim.walls.disc_friction, float)
    if len(wall_friction) != len(wall_diam):
        wall_friction = np.ones(len(wall_diam))
    bad = ~np.isin(wall_friction, (0.0, 1.0))
    if bad.any():
        raise SceneError(
            "walls.friction", float(wall_friction[bad][0]), "LAMMPS export needs 0 or 1"
        )
    wall_type = np.zeros(len(wall_diam), np.int64)
    for flag in (1.0, 0.0):
        where = np.flatnonzero(wall_friction == flag)
        if len(where):
            add("wall", wall_diam[where], bool(flag), wall_type, where)
    free_diam = np.asarray(s.diam[s.alive], float)
    free_type = np.zeros(len(free_diam), np.int64)
    if len(free_diam):
        add("free", free_diam, True, free_type, np.arange(len(free_diam)))
    return LammpsTypes(types, wall_type, free_type, math.expm1(0.5 * worst))


def _model(sim: Simulation) -> _Model:
    names = list(sim.scene.table("forces"))
    registry = sim.plugins.registry("force_law")

    def name_of(law: object) -> str:
        return next((n for n in names if registry.get(n) is type(law)), type(law).__name__)

    normal: str | None = None
    stiffness = 0.0
    gamma, clip, gamma_s = 0.0, False, 0.0
    k_s: float | None = None
    mu: float | None = None
    for law in sim.force_laws:
        qual = _qualname(law)
        field = f"forces.{name_of(law)}"
        if qual not in _FORCES:
            raise SceneError(field, qual, "force law has no LAMMPS pair_style granular equivalent")
        kind = type(law).__name__
        if kind in ("Hertz", "Hooke"):
            if normal is not None:
                raise SceneError(field, kind, "LAMMPS takes one normal elastic law per pair")
            if clip:
                raise SceneError(field, kind, "must come before the clipped normal dashpot")
            normal = "hertz" if kind == "Hertz" else "hooke"
            stiffness = float(law.Y if kind == "Hertz" else law.k)  # type: ignore[attr-defined]
        elif kind == "NormalDashpot":
            gamma = float(law.gamma)  # type: ignore[attr-defined]
            clip = bool(law.clip)  # type: ignore[attr-defined]
        elif kind == "ViscousShear":
            gamma_s = float(law.gamma_s)  # type: ignore[attr-defined]
        else:  # Cundall
            k_s = float(law.k_s)  # type: ignore[attr-defined]
            mu = float(law.mu)  # type: ignore[attr-defined]
    if normal is None:
        raise SceneError("forces", names, "LAMMPS needs a normal law (hertz or hooke)")
    if gamma_s > 0 and gamma == 0:
        raise SceneError(
            "forces.viscous_shear.gamma_s",
            gamma_s,
            "LAMMPS sets tangential damping as x_gamma_t * gamma: needs a normal dashpot > 0",
        )
    return _Model(normal, stiffness, gamma, clip, gamma_s, k_s, mu)


def _outlets(sim: Simulation) -> list[_Outlet]:
    names = list(sim.scene.table("sources"))
    outlets = []
    for name, source in zip(names, sim.sources, strict=False):
        qual = _qualname(source)
        if qual != f"{_BUILTIN}.sources.Outlet":
            raise SceneError(f"sources.{name}", qual, "no LAMMPS equivalent in the export")
        if getattr(source, "opens_at", 0.0) > 0:
            raise SceneError(
                f"sources.{name}.opens_at",
                source.opens_at,  # type: ignore[attr-defined]
                "the gate is a line wall, which LAMMPS's granular pair style cannot express",
            )
        outlets.append(_Outlet(float(source.below), int(source.every)))  # type: ignore[attr-defined]
    return outlets


def _check_supported(sim: Simulation) -> None:
    if sim.lines is not None or len(sim.walls.seg_a):
        raise SceneError(
            "walls.model",
            sim.scene.table("walls").get("model"),
            "exact line walls have no LAMMPS pair_style granular equivalent; use particle_wall",
        )
    integrator = _qualname(sim.integrator)
    if integrator != f"{_BUILTIN}.integrators.VelocityVerlet":
        raise SceneError(
            "integrator.name",
            sim.scene.table("integrator").get("name"),
            "only velocity_verlet has a LAMMPS equivalent (fix nve)",
        )
    if sim.scene.units not in LAMMPS_UNITS:
        raise SceneError("scene.units", sim.scene.units, "no LAMMPS unit style for it")
    if sim.state.n_alive == 0:
        raise SceneError("particles.count", 0, "no free particles to export")


def _pair_line(a: AtomType, b: AtomType, model: _Model) -> str:
    if model.normal == "hertz":
        ra, rb = 0.5 * a.diameter, 0.5 * b.diameter
        k_n = model.stiffness / math.sqrt(ra * rb / (ra + rb))
    else:
        k_n = model.stiffness
    line = f"pair_coeff {a.index} {b.index} {model.normal} {_num(k_n)} {_num(model.gamma)}"
    frictional = a.friction and b.friction
    x_gamma_t = model.gamma_s / model.gamma if model.gamma > 0 else 0.0
    if not frictional:
        line += " tangential linear_nohistory 0.0 0.0"
    elif model.k_s is not None:
        line += f" tangential linear_history {_num(model.k_s)} {_num(x_gamma_t)} {_num(model.mu)}"
    elif model.gamma_s > 0:
        line += f" tangential linear_nohistory {_num(x_gamma_t)} {_num(_NO_CAP_MU)}"
    else:
        line += " tangential linear_nohistory 0.0 0.0"
    line += " damping mass_velocity"
    if model.clip:
        line += " limit_damping"
    return line


def _ranges(indices: list[int]) -> str:
    """``[3, 4, 5, 7]`` -> ``"3:5 7"`` for LAMMPS's group command."""
    parts, start = [], None
    for k, value in enumerate(indices):
        if start is None:
            start = value
        if k + 1 == len(indices) or indices[k + 1] != value + 1:
            parts.append(str(start) if start == value else f"{start}:{value}")
            start = None
    return " ".join(parts)


def export_lammps(
    sim: Simulation,
    out_dir: str | Path,
    steps: int | None = None,
    *,
    name: str | None = None,
    kn_tolerance: float = DEFAULT_KN_TOLERANCE,
    delete_every: int | None = None,
    thermo_every: int | None = None,
) -> LammpsExportInfo:
    """Like ``write_lammps``, returning the paths, the atom types and the step count."""
    outlets = _outlets(sim)  # first: an outlet gate also shows as a line wall
    _check_supported(sim)
    model = _model(sim)
    # a linear spring is the same for every pair: no binning needed
    types = lammps_types(sim, math.inf if model.normal == "hooke" else kn_tolerance)
    if model.normal == "hooke":
        types.hertz_error = 0.0
    scene = sim.scene
    steps = scene.steps if steps is None else int(steps)
    if steps < 0:
        raise SceneError("steps", steps, "must be >= 0")
    if delete_every is not None and delete_every < 1:
        raise SceneError("delete_every", delete_every, "must be >= 1")
    if thermo_every is None:
        thermo_every = max(1, min(1000, steps // 10))
    if thermo_every < 1:
        raise SceneError("thermo_every", thermo_every, "must be >= 1")
    name = name or scene.name
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data_path = out / f"{name}.data"
    script_path = out / f"{name}.in"

    s = sim.state
    alive = np.flatnonzero(s.alive)
    wall_pos = np.asarray(s.pos_all[: s.n_walls])
    wall_diam = np.asarray(s.diam_all[: s.n_walls], float)
    free_pos = np.asarray(s.pos[alive])
    free_vel = np.asarray(s.vel[alive])
    free_diam = np.asarray(s.diam[alive], float)
    free_mass = np.asarray(s.mass[alive], float)
    wall_mass = sim.mass_of(wall_diam)
    n_walls, n_free = len(wall_pos), len(free_pos)
    # atom IDs: wall discs 1..n_walls, then n_walls + 1 + granflow's particle id
    free_ids = n_walls + 1 + np.asarray(s.ids[alive], np.int64)

    # the box: every atom, the outlets, and room for particles falling between deletions
    all_pos = np.concatenate((wall_pos, free_pos))
    d_max = float(np.concatenate((wall_diam, free_diam)).max())
    pad = 5.0 * max(scene.d0, d_max)
    x_lo, x_hi = float(all_pos.real.min()) - pad, float(all_pos.real.max()) + pad
    y_lo, y_hi = float(all_pos.imag.min()) - pad, float(all_pos.imag.max()) + pad
    if outlets:
        every = max(delete_every or o.every for o in outlets)
        fall_time = every * sim.dt
        span = y_hi - min(o.below for o in outlets)
        speed = math.sqrt(2.0 * scene.gravity * span) + float(np.abs(free_vel).max(initial=0))
        drop = speed * fall_time + 0.5 * scene.gravity * fall_time**2
        y_lo = min(y_lo, min(o.below for o in outlets) - max(pad, 2.0 * drop))

    # data file
    rows = []
    header = (
        f"LAMMPS data file written by granflow {__version__} for scene {scene.name!r} "
        f"at step {sim.step}\n\n"
        f"{n_walls + n_free} atoms\n{len(types.types)} atom types\n\n"
        f"{_num(x_lo)} {_num(x_hi)} xlo xhi\n{_num(y_lo)} {_num(y_hi)} ylo yhi\n"
        "-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n"
    )
    # LAMMPS sets mass = density * (pi/6) d^3 for atom_style sphere, also in 2D
    volume = math.pi / 6.0
    for k in range(n_walls):
        d = wall_diam[k]
        rho = wall_mass[k] / (volume * d**3)
        z = wall_pos[k]
        rows.append(
            f"{k + 1} {types.wall_type[k]} {_num(d)} {_num(rho)} {_num(z.real)} {_num(z.imag)} 0\n"
        )
    for k in range(n_free):
        d = free_diam[k]
        rho = free_mass[k] / (volume * d**3)
        z = free_pos[k]
        rows.append(
            f"{free_ids[k]} {types.free_type[k]} {_num(d)} {_num(rho)} "
            f"{_num(z.real)} {_num(z.imag)} 0\n"
        )
    text = header + "".join(rows)
    if np.any(free_vel != 0):
        # LAMMPS wants a line per atom: the wall discs at rest, then the free particles
        text += (
            "\nVelocities\n\n"
            + "".join(f"{k + 1} 0 0 0 0 0 0\n" for k in range(n_walls))
            + "".join(
                f"{free_ids[k]} {_num(v.real)} {_num(v.imag)} 0 0 0 0\n"
                for k, v in enumerate(free_vel)
            )
        )
    data_path.write_text(text)

    # input script
    wall_types = [t.index for t in types.types if t.kind == "wall"]
    free_types = [t.index for t in types.types if t.kind == "free"]
    units = LAMMPS_UNITS[scene.units]
    lines = [
        f"# LAMMPS input written by granflow {__version__} for scene {scene.name!r}",
        f"# ({n_walls} fixed wall discs, {n_free} free particles, {steps} steps of {sim.dt} s).",
        f"# Units: granflow {scene.units!r} -> LAMMPS {units!r}"
        + (" (d0 = 1, mass of a d0 particle = 1, time in s)." if scene.units == "paper" else "."),
        "# Run it from this folder: lmp -in " + script_path.name,
        "# Model: F_n = "
        + ("Y xi^1.5" if model.normal == "hertz" else "k xi")
        + " + gamma m_eff v_n; F_t = -gamma_s m_eff v_t - k_s delta_s,",
        "# capped at mu |F_n|; no rotation; walls fixed with infinite mass.",
        *(
            [
                "# Hertz: k_n = Y / sqrt(R_eff) per type pair; the Hertz force of any pair is "
                f"within {100 * types.hertz_error:.3g} % of Y xi^1.5",
                f"# (diameter bins of width {4 * math.log1p(kn_tolerance):.3g} in ln d, one type "
                "per diameter where few; each atom keeps its exact diameter).",
            ]
            if model.normal == "hertz"
            else ["# Hooke: k_n = k for every pair (exact)."]
        ),
        "# Atom types:",
    ]
    for t in types.types:
        lines.append(
            f"#   type {t.index}: {t.kind}, d_rep = {_num(t.diameter)}, d in "
            f"[{_num(t.d_min)}, {_num(t.d_max)}], {t.count} atoms"
            + ("" if t.friction else ", no friction")
        )
    lines += [
        "",
        f"units {units}",
        "dimension 2",
        "boundary fm fm p",
        "atom_style sphere",
        "comm_modify vel yes",
        f"read_data {data_path.name}",
        "",
        f"group free type {_ranges(free_types)}",
    ]
    if wall_types:
        lines.append(f"group walls type {_ranges(wall_types)}")
    lines += [
        "",
        f"neighbor {_num(sim.neighbours.skin)} bin",
        "neigh_modify delay 0 every 1 check yes"
        + (" exclude group walls walls" if wall_types else ""),
        "pair_style granular",
    ]
    for a_pos, a in enumerate(types.types):
        for b in types.types[a_pos:]:
            lines.append(_pair_line(a, b, model))
    lines += ["", f"timestep {_num(sim.dt)}"]
    if wall_types:
        lines.append("fix walls walls freeze")
    lines.append("fix integrate free nve")
    if scene.gravity > 0:
        lines.append(f"fix gravity free gravity {_num(scene.gravity)} vector 0 -1 0")
    seed = 1 + scene.seed % 900_000_000
    for k, outlet in enumerate(outlets):
        every = delete_every or outlet.every
        lines += [
            f"region outlet{k} block INF INF INF {_num(outlet.below)} INF INF",
            f"fix outlet{k} free evaporate {every} {n_free} outlet{k} {seed + k}",
        ]
    lines += [
        "",
        "variable particles equal count(free)",
        "thermo_style custom step time v_particles",
        "thermo_modify norm no",
        f"thermo {thermo_every}",
        f"run {steps}",
    ]
    for k in range(len(outlets)):
        lines += [
            f"group fallen{k} region outlet{k}",
            f"group fallen{k} intersect fallen{k} free",
            f"delete_atoms group fallen{k} compress no",
        ]
    lines.append('print "particles_left ${particles}"')
    script_path.write_text("\n".join(lines) + "\n")
    return LammpsExportInfo(script_path, data_path, types, steps)


def write_lammps(
    sim: Simulation,
    out_dir: str | Path,
    steps: int | None = None,
    *,
    name: str | None = None,
    kn_tolerance: float = DEFAULT_KN_TOLERANCE,
    delete_every: int | None = None,
    thermo_every: int | None = None,
) -> Path:
    """Write ``NAME.in`` and ``NAME.data`` (NAME: the scene's name) into ``out_dir`` for
    the simulation as built (or as it stands now) and return the input script's path.

    ``steps``: the ``run`` length (the scene's ``steps`` when None). ``kn_tolerance``: the
    largest relative error allowed in the Hertz force from binning diameters into types.
    ``delete_every``: steps between outlet deletions (the outlet's ``every`` when None).
    ``thermo_every``: steps between thermo lines (the particle count). Raises ``SceneError``
    for scenes LAMMPS cannot express. Run the script from ``out_dir``.
    """
    return export_lammps(
        sim,
        out_dir,
        steps,
        name=name,
        kn_tolerance=kn_tolerance,
        delete_every=delete_every,
        thermo_every=thermo_every,
    ).script
