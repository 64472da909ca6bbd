"""Export a built scene to a LAMMPS input script and data file.

The export writes the scene exactly as granflow built it (the same wall discs, free particles,
diameters, masses and velocities) and translates the paper's force model into
``pair_style granular``. It reads an ``Exportable``: the particle state, the walls and the
plugins as built (``Exportable.build``, no run assembled), or as a simulation holds them now
(``Exportable.of``).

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
  normal one) and mu_s = mu; both codes cap at mu ``|F_n|`` with F_n including the dashpot.
- Walls: ``fix freeze`` on the wall discs, so that LAMMPS takes m_eff as the free particle's
  mass (infinite wall mass), and no wall-wall neighbour pairs.
- Rotation: without ``[rotation]``, ``fix nve`` (velocity Verlet, positions and velocities
  only); angular velocities stay zero, so torques have no effect. With it, ``fix
  nve/sphere`` (``disc`` where ``inertia = "disc"``: I = m r^2 / 2) and the spins in the
  data file's velocities; the lever arms are pair granular's, as granflow's are. A rolling
  resistance has no mapping (LAMMPS's rolling models are springs with history) and is
  refused.
- Outlets: ``fix evaporate`` deletes the free particles below ``below`` every
  ``delete_every`` steps (the outlet's own ``every`` by default), and once more after the run.

The exporter knows LAMMPS, not the plugins: each plugin package maps its classes to their
parts (``lammps_model``) through the ``granflow_lammps_mappings`` hook, read into a registry
by ``lammps_mappings``, and a subclass of a built-in exports as the built-in does. A force
law's mapping gives its share of the pair model (``LammpsContact``: normal model, damping,
limit_damping, tangential damping and spring), a wall model's its discs as frozen atoms
(``FrozenDiscs``), an integrator's its fix style (``"nve"``), a sink's its deletion of fallen
particles (``Evaporate``). What cannot be expressed (a class with no mapping, or a mapping
that raises ``NotExpressible`` for one of its parameters: exact line walls, an outlet gate,
integrators other than velocity Verlet, the refill) raises ``SceneError`` in one line naming
the scene field and the plugin's class. Observers are left out; they do not change the
dynamics.
Contact history (the Cundall springs) is not exported, so export before the first step for a
start identical to granflow's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..build import masses
from ..errors import SceneError
from ..scene_keys import AUTO
from .exportable import Exportable
from .lammps_mappings import LammpsMappings, force_model, integrator_fix, sinks, wall_discs
from .lammps_model import FrozenDiscs, NormalModel, num

LAMMPS_UNITS = {"paper": "lj", "si": "si"}
DEFAULT_KN_TOLERANCE = 0.0025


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

    ``hertz_error`` bounds ``|F_lammps / F_granflow - 1|`` of the Hertz force over every pair
    of atoms (0 when all types are exact).
    """

    types: list[AtomType]
    wall_type: np.ndarray
    free_type: np.ndarray
    hertz_error: float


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


def lammps_types(sim: Exportable, kn_tolerance: float = DEFAULT_KN_TOLERANCE) -> LammpsTypes:
    """Atom types for ``sim``: wall discs by (diameter, friction), free particles binned
    by diameter so that the Hertz force of every pair is within ``kn_tolerance``
    (relative) of granflow's. A group with at most 8 distinct diameters, or
    ``kn_tolerance = 0``, gets one exact type per diameter (LAMMPS then holds one
    coefficient set per pair of types: keep that for small scenes)."""
    return _types(sim, kn_tolerance, wall_discs(sim, LammpsMappings(sim.plugins)))


def _types(sim: Exportable, kn_tolerance: float, discs: FrozenDiscs | None) -> LammpsTypes:
    """``lammps_types`` with the wall discs as the wall model described them."""
    if not kn_tolerance >= 0:
        raise SceneError("kn_tolerance", kn_tolerance, "must be >= 0")
    s = sim.state
    # |ln(F_lammps / F_granflow)| <= max |ln(d / d_rep)| / 2 <= width / 4
    width = 4.0 * math.log1p(kn_tolerance)
    types: list[AtomType] = []
    worst = 0.0

    def add(
        kind: str, diam: np.ndarray, friction: bool, out: np.ndarray, where: np.ndarray
    ) -> None:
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
    frictional = np.zeros(0, bool) if discs is None else np.asarray(discs.frictional, bool)
    wall_type = np.zeros(len(wall_diam), np.int64)
    for flag in (True, False):
        where = np.flatnonzero(frictional == flag)
        if len(where):
            add("wall", wall_diam[where], flag, wall_type, where)
    free_diam = np.asarray(s.diam[s.alive], float)
    free_type = np.zeros(len(free_diam), np.int64)
    if len(free_diam):
        add("free", free_diam, True, free_type, np.arange(len(free_diam)))
    return LammpsTypes(types, wall_type, free_type, math.expm1(0.5 * worst))


def _check_supported(sim: Exportable) -> None:
    if sim.line_walls:
        raise SceneError(
            "walls.model",
            sim.scene.table("walls").get("model"),
            "exact line walls have no LAMMPS pair_style granular equivalent; use particle_wall",
        )
    if sim.scene.units not in LAMMPS_UNITS:
        raise SceneError("scene.units", sim.scene.units, "no LAMMPS unit style for it")
    if sim.state.n_alive == 0:
        raise SceneError("particles.count", 0, "no free particles to export")
    if sim.scene.table("neighbours")["skin"] == AUTO:
        raise SceneError(
            "neighbours.skin",
            AUTO,
            "is chosen by granflow's own timing: export a number (granflow tune SCENE --write)",
        )


def _normal_comment(normal: NormalModel, error: float, kn_tolerance: float) -> list[str]:
    """The script's comment on how k_n reproduces the normal law."""
    label = normal.name.capitalize()
    if not normal.per_pair:
        return [f"# {label}: k_n = {normal.symbol} for every pair (exact)."]
    return [
        f"# {label}: k_n = {normal.symbol} / sqrt(R_eff) per type pair; the {label} force of "
        f"any pair is within {100 * error:.3g} % of {normal.formula}",
        f"# (diameter bins of width {4 * math.log1p(kn_tolerance):.3g} in ln d, one type "
        "per diameter where few; each atom keeps its exact diameter).",
    ]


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
    sim: Exportable,
    out_dir: str | Path,
    steps: int | None = None,
    *,
    name: str | None = None,
    kn_tolerance: float = DEFAULT_KN_TOLERANCE,
    delete_every: int | None = None,
    thermo_every: int | None = None,
) -> LammpsExportInfo:
    """Like ``write_lammps``, returning the paths, the atom types and the step count."""
    mappings = LammpsMappings(sim.plugins)
    outlets = sinks(sim, mappings)  # first: an outlet gate also shows as a line wall
    discs = wall_discs(sim, mappings)  # before the check for line walls: a model names itself
    _check_supported(sim)
    fix_style = integrator_fix(sim, mappings)
    model = force_model(sim, mappings)
    # a k_n the same for every pair (a linear spring) needs no binning
    types = _types(sim, kn_tolerance if model.normal.per_pair else math.inf, discs)
    if not model.normal.per_pair:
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
    spins = [num(w) for w in s.omega[alive]] if s.spinning else ["0"] * len(alive)
    free_diam = np.asarray(s.diam[alive], float)
    free_mass = np.asarray(s.mass[alive], float)
    wall_mass = masses(scene, wall_diam)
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
        fall_time = every * scene.dt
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
        f"{num(x_lo)} {num(x_hi)} xlo xhi\n{num(y_lo)} {num(y_hi)} ylo yhi\n"
        "-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n"
    )
    # LAMMPS sets mass = density * (pi/6) d^3 for atom_style sphere, also in 2D
    volume = math.pi / 6.0
    for k in range(n_walls):
        d = wall_diam[k]
        rho = wall_mass[k] / (volume * d**3)
        z = wall_pos[k]
        rows.append(
            f"{k + 1} {types.wall_type[k]} {num(d)} {num(rho)} {num(z.real)} {num(z.imag)} 0\n"
        )
    for k in range(n_free):
        d = free_diam[k]
        rho = free_mass[k] / (volume * d**3)
        z = free_pos[k]
        rows.append(
            f"{free_ids[k]} {types.free_type[k]} {num(d)} {num(rho)} "
            f"{num(z.real)} {num(z.imag)} 0\n"
        )
    text = header + "".join(rows)
    if np.any(free_vel != 0) or (s.spinning and np.any(s.omega[alive] != 0)):
        # LAMMPS wants a line per atom (vx vy vz wx wy wz): the wall discs at rest, then the
        # free particles, spinning about z
        text += (
            "\nVelocities\n\n"
            + "".join(f"{k + 1} 0 0 0 0 0 0\n" for k in range(n_walls))
            + "".join(
                f"{free_ids[k]} {num(v.real)} {num(v.imag)} 0 0 0 {spins[k]}\n"
                for k, v in enumerate(free_vel)
            )
        )
    data_path.write_text(text, "utf-8")

    # input script
    wall_types = [t.index for t in types.types if t.kind == "wall"]
    free_types = [t.index for t in types.types if t.kind == "free"]
    units = LAMMPS_UNITS[scene.units]
    lines = [
        f"# LAMMPS input written by granflow {__version__} for scene {scene.name!r}",
        f"# ({n_walls} fixed wall discs, {n_free} free particles, {steps} steps of {scene.dt} s).",
        f"# Units: granflow {scene.units!r} -> LAMMPS {units!r}"
        + (" (d0 = 1, mass of a d0 particle = 1, time in s)." if scene.units == "paper" else "."),
        "# Run it from this folder: lmp -in " + script_path.name,
        f"# Model: F_n = {model.normal.formula} + gamma m_eff v_n; "
        "F_t = -gamma_s m_eff v_t - k_s delta_s,",
        "# capped at mu |F_n|; "
        + (
            f"rotation ({scene.table('rotation')['inertia']}s: torque arm r - xi/2, slip at r)"
            if "rotation" in scene.data
            else "no rotation"
        )
        + "; walls fixed with infinite mass.",
        *_normal_comment(model.normal, types.hertz_error, kn_tolerance),
        "# Atom types:",
    ]
    for t in types.types:
        lines.append(
            f"#   type {t.index}: {t.kind}, d_rep = {num(t.diameter)}, d in "
            f"[{num(t.d_min)}, {num(t.d_max)}], {t.count} atoms"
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
        f"neighbor {num(float(scene.table('neighbours')['skin']))} bin",
        "neigh_modify delay 0 every 1 check yes"
        + (" exclude group walls walls" if wall_types else ""),
        "pair_style granular",
    ]
    for a_pos, a in enumerate(types.types):
        for b in types.types[a_pos:]:
            frictional = a.friction and b.friction
            lines.append(model.pair_coeff(a.index, b.index, a.diameter, b.diameter, frictional))
    lines += ["", f"timestep {num(scene.dt)}"]
    if wall_types:
        lines.append("fix walls walls freeze")
    lines.append(f"fix integrate free {fix_style}")
    if scene.gravity > 0:
        lines.append(f"fix gravity free gravity {num(scene.gravity)} vector 0 -1 0")
    seed = 1 + scene.seed % 900_000_000
    for k, outlet in enumerate(outlets):
        every = delete_every or outlet.every
        lines += [
            f"region outlet{k} block INF INF INF {num(outlet.below)} INF INF",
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
    script_path.write_text("\n".join(lines) + "\n", "utf-8")
    return LammpsExportInfo(script_path, data_path, types, steps)


def write_lammps(
    sim: Exportable,
    out_dir: str | Path,
    steps: int | None = None,
    *,
    name: str | None = None,
    kn_tolerance: float = DEFAULT_KN_TOLERANCE,
    delete_every: int | None = None,
    thermo_every: int | None = None,
) -> Path:
    """Write ``NAME.in`` and ``NAME.data`` (NAME: the scene's name) into ``out_dir`` for
    ``sim`` (a scene as built, ``Exportable.build``, or a simulation as it stands now,
    ``Exportable.of``) and return the input script's path.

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
