"""The LAMMPS export: files, counts and coefficients; and, where LAMMPS is importable, runs
of the exported scenes against granflow's own."""

from __future__ import annotations

import contextlib
import ctypes
import math
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import granflow
from granflow.errors import SceneError
from granflow.export import Exportable, export_lammps, lammps_types, write_lammps

# -- reading the files back -------------------------------------------------------------------


def read_data(path: Path) -> dict[str, Any]:
    """Header counts, box and the Atoms (and Velocities) rows of an exported data file."""
    lines = path.read_text().splitlines()
    out: dict[str, Any] = {"atoms": None, "types": None, "rows": [], "velocities": []}
    section = None
    for line in lines[1:]:
        words = line.split()
        if not words:
            continue
        if words[-1] == "atoms" and len(words) == 2:
            out["atoms"] = int(words[0])
        elif words[-2:] == ["atom", "types"]:
            out["types"] = int(words[0])
        elif words[-2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
            out[words[-2][0]] = (float(words[0]), float(words[1]))
        elif words[0] in ("Atoms", "Velocities"):
            section = words[0]
        elif section == "Atoms":
            i, t, d, rho, x, y, z = words
            out["rows"].append((int(i), int(t), float(d), float(rho), float(x), float(y), float(z)))
        elif section == "Velocities":
            out["velocities"].append((int(words[0]), *map(float, words[1:])))
    return out


def pair_coeffs(script: Path) -> dict[tuple[int, int], list[str]]:
    """``pair_coeff I J ...`` lines of a script, by (I, J)."""
    coeffs = {}
    for line in script.read_text().splitlines():
        if line.startswith("pair_coeff"):
            words = line.split()
            coeffs[(int(words[1]), int(words[2]))] = words[3:]
    return coeffs


def r_eff(d_a: float, d_b: float) -> float:
    return 0.25 * d_a * d_b / (0.5 * (d_a + d_b))


@pytest.fixture
def hopper_export(small_hopper: granflow.Scene, tmp_path: Path):
    sim = Exportable.build(small_hopper)
    info = export_lammps(sim, tmp_path, steps=300)
    return sim, info


# -- files, counts, coefficients ----------------------------------------------------------------


def test_write_lammps_returns_script_beside_data(small_hopper, tmp_path):
    sim = Exportable.build(small_hopper)
    script = write_lammps(sim, tmp_path / "out")
    assert script == tmp_path / "out" / "small_hopper.in"
    assert (tmp_path / "out" / "small_hopper.data").is_file()
    text = script.read_text()
    assert "read_data small_hopper.data" in text
    assert f"run {small_hopper.steps}\n" in text
    assert "run 123\n" in write_lammps(sim, tmp_path / "short", steps=123).read_text()


def test_data_file_holds_granflow_atoms_exactly(hopper_export):
    sim, info = hopper_export
    data = read_data(info.data)
    s = sim.state
    n_walls, n_free = s.n_walls, s.n_alive
    assert data["atoms"] == n_walls + n_free == len(data["rows"])
    assert data["types"] == len(info.types.types)
    rows = np.array(data["rows"])
    ids, types, diam, rho, x, y, z = rows.T
    assert np.all(z == 0)
    assert set(types.astype(int)) <= set(range(1, data["types"] + 1))
    walls, free = rows[:n_walls], rows[n_walls:]
    np.testing.assert_array_equal(walls[:, 4] + 1j * walls[:, 5], s.pos_all[:n_walls])
    np.testing.assert_array_equal(walls[:, 2], s.diam_all[:n_walls])
    np.testing.assert_array_equal(free[:, 0].astype(int), n_walls + 1 + s.ids)
    np.testing.assert_array_equal(free[:, 4] + 1j * free[:, 5], s.pos)
    np.testing.assert_array_equal(free[:, 2], s.diam)
    # LAMMPS's atom_style sphere sets mass = density * pi/6 d^3, in 2D too
    mass = free[:, 3] * math.pi / 6 * free[:, 2] ** 3
    np.testing.assert_allclose(mass, s.mass, rtol=1e-14)
    np.testing.assert_allclose(mass, (free[:, 2] / sim.scene.d0) ** 3, rtol=1e-14)  # sphere law
    # every atom inside the box, with room below the outlet
    assert data["x"][0] < x.min() and x.max() < data["x"][1]
    assert data["y"][0] < -1.0 - 5 < y.min() and y.max() < data["y"][1]
    assert data["velocities"] == []  # all at rest


def test_pair_coefficients_give_hertz_force(hopper_export):
    sim, info = hopper_export
    forces = sim.scene.table("forces")
    y, gamma = forces["hertz"]["Y"], forces["normal_dashpot"]["gamma"]
    k_s, mu = forces["cundall"]["k_s"], forces["cundall"]["mu"]
    gamma_s = forces["viscous_shear"]["gamma_s"]
    types = info.types.types
    coeffs = pair_coeffs(info.script)
    assert len(coeffs) == len(types) * (len(types) + 1) // 2
    for a in types:
        for b in types[a.index - 1 :]:
            words = coeffs[(a.index, b.index)]
            assert words[0] == "hertz"
            k_n = float(words[1])
            assert k_n * math.sqrt(r_eff(a.diameter, b.diameter)) == pytest.approx(y, rel=1e-14)
            assert float(words[2]) == gamma
            assert words[3:8] == ["tangential", "linear_history", repr(k_s), repr(gamma_s / gamma),
                                  repr(mu)]  # fmt: skip
            assert words[8:] == ["damping", "mass_velocity"]


def test_binning_bounds_the_hertz_error(small_hopper):
    sim = Exportable.build(small_hopper)
    s = sim.state
    d_all = np.concatenate((s.diam_all[: s.n_walls], s.diam))
    for tol in (0.01, 0.0025, 0.0005):
        types = lammps_types(sim, tol)
        assert 0 < types.hertz_error <= tol
        rep = np.array([0.0] + [t.diameter for t in types.types])
        t_all = np.concatenate((types.wall_type, types.free_type))
        i, j = np.triu_indices(len(d_all), 1)
        ratio = np.sqrt(r_eff(d_all[i], d_all[j]) / r_eff(rep[t_all[i]], rep[t_all[j]]))
        assert np.abs(ratio - 1).max() <= types.hertz_error * (1 + 1e-12)
    coarse, fine = lammps_types(sim, 0.01), lammps_types(sim, 0.0005)
    assert len(coarse.types) < len(fine.types)
    walls = [t for t in fine.types if t.kind == "wall"]
    assert sorted(t.diameter for t in walls) == [0.4, 0.8]  # wall sizes are exact types
    exact = lammps_types(sim, 0.0)
    assert exact.hertz_error == 0.0
    assert len(exact.types) == 2 + len(np.unique(s.diam))


def test_monodisperse_scene_has_one_free_type(small_hopper, tmp_path):
    sim = Exportable.build(small_hopper.with_overrides(**{"particles.width": 0.0}))
    info = export_lammps(sim, tmp_path)
    assert [t.kind for t in info.types.types] == ["wall", "wall", "free"]
    assert info.types.hertz_error == 0.0


def test_script_commands(hopper_export):
    sim, info = hopper_export
    text = info.script.read_text()
    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    n_types = len(info.types.types)
    for expected in (
        "units lj",
        "dimension 2",
        "atom_style sphere",
        "comm_modify vel yes",
        f"group free type 3:{n_types}",
        "group walls type 1:2",
        "neighbor 0.2 bin",
        "neigh_modify delay 0 every 1 check yes exclude group walls walls",
        "pair_style granular",
        "timestep 0.0002",
        "fix walls walls freeze",
        "fix integrate free nve",
        "fix gravity free gravity 10.0 vector 0 -1 0",
        "region outlet0 block INF INF INF -1.0 INF INF",
        f"fix outlet0 free evaporate 10 {sim.state.n_alive} outlet0 8",
        "thermo_style custom step time v_particles",
        "thermo_modify norm no",
        "run 300",
        'print "particles_left ${particles}"',
    ):
        assert expected in lines, expected
    assert "nve/sphere" not in text and "limit_damping" not in text
    assert lines.index("run 300") < lines.index('print "particles_left ${particles}"')
    export_lammps(sim, info.script.parent / "b", delete_every=500, thermo_every=50)
    other = (info.script.parent / "b" / "small_hopper.in").read_text()
    assert "evaporate 500 " in other and "\nthermo 50\n" in other


def test_options_map_to_lammps_keywords(small_hopper, tmp_path):
    scene = small_hopper.with_overrides(
        **{"walls.friction": False, "forces.normal_dashpot.clip": True}
    )
    info = export_lammps(Exportable.build(scene), tmp_path)
    coeffs = pair_coeffs(info.script)
    walls = {t.index for t in info.types.types if t.kind == "wall"}
    for (a, b), words in coeffs.items():
        assert words[-1] == "limit_damping"
        if a in walls or b in walls:
            assert words[3:6] == ["tangential", "linear_nohistory", "0.0"]
        else:
            assert words[3:5] == ["tangential", "linear_history"]


def test_hooke_and_no_friction_laws(tmp_path):
    scene = granflow.load_scene("two_discs").with_overrides(
        **{"forces": {"hooke": {"k": 5000.0}, "normal_dashpot": {"gamma": 50.0}}}
    )
    info = export_lammps(Exportable.build(scene), tmp_path)
    (words,) = pair_coeffs(info.script).values()
    assert words[:3] == ["hooke", "5000.0", "50.0"]
    assert words[3:7] == ["tangential", "linear_nohistory", "0.0", "0.0"]
    text = info.script.read_text()
    for absent in ("fix gravity", "freeze", "evaporate", "group walls"):
        assert absent not in text  # no gravity, walls or outlet in this scene
    data = read_data(info.data)
    assert len(data["velocities"]) == 2 and data["velocities"][0][1] == 0.5


def test_export_mid_run_keeps_ids_and_velocities(small_hopper, tmp_path):
    sim = granflow.Simulation(small_hopper)
    sim.run(8000)
    info = export_lammps(Exportable.of(sim), tmp_path, steps=100)
    data = read_data(info.data)
    ids, pos, vel = granflow_live(sim)
    n_walls = sim.state.n_walls
    assert len(ids) < small_hopper.table("particles")["count"]  # some were discharged
    assert data["atoms"] == n_walls + len(ids) == len(data["velocities"])
    rows = np.array(data["rows"])
    order = np.argsort(rows[n_walls:, 0])
    np.testing.assert_array_equal(rows[n_walls:, 0][order], ids)
    np.testing.assert_array_equal((rows[n_walls:, 4] + 1j * rows[n_walls:, 5])[order], pos)
    v = np.array(data["velocities"])
    assert np.all(v[:n_walls, 1:] == 0)
    np.testing.assert_array_equal((v[n_walls:, 1] + 1j * v[n_walls:, 2])[order], vel)
    if LAMMPS is not None:  # both codes discharge what falls out in the next 100 steps
        sim.run(100)
        assert run_lammps(info.script)["left"] == sim.state.n_alive


@pytest.mark.parametrize("inertia", ["disc", "sphere"])
def test_rotation_exports_as_nve_sphere_with_the_spins(small_hopper, tmp_path, inertia):
    """fix nve/sphere (disc: I = m r^2 / 2, as granflow's disc inertia) and each free
    particle's omega as the last of its velocities."""
    sim = granflow.Simulation(small_hopper.with_overrides(rotation={"inertia": inertia}))
    sim.run(4000)
    assert np.any(sim.state.omega != 0)
    info = export_lammps(Exportable.of(sim), tmp_path, steps=100)
    script = info.script.read_text().splitlines()
    expected = "fix integrate free nve/sphere" + (" disc" if inertia == "disc" else "")
    assert expected in script and "fix integrate free nve" not in script
    v = np.array(read_data(info.data)["velocities"])
    n_walls = sim.state.n_walls
    assert np.all(v[:n_walls, 1:] == 0)
    order = np.argsort(v[n_walls:, 0])
    alive = sim.state.alive
    by_id = np.argsort(sim.state.ids[alive])
    np.testing.assert_array_equal(v[n_walls:, 6][order], sim.state.omega[alive][by_id])
    assert np.all(v[n_walls:, 4:6] == 0)


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"sources.outlet.opens_at": 0.5}, "sources.outlet.opens_at"),
        ({"sources.refill": {"every": 100}}, "sources.refill"),
        ({"integrator.name": "gear5"}, "integrator.name"),
        ({"forces.normal_dashpot.gamma": 0.0}, "forces.viscous_shear"),
        ({"forces.hooke": {"k": 1000.0}}, "forces.hooke"),
        ({"rotation": {}, "forces.rolling_resistance": {"mu_r": 0.1}}, "forces.rolling_resistance"),
        ({"rotation": {}, "integrator.name": "gear5"}, "integrator.name"),
    ],
)
def test_unexpressible_scenes_raise(small_hopper, tmp_path, overrides, field):
    sim = Exportable.build(small_hopper.with_overrides(**overrides))
    with pytest.raises(SceneError) as err:
        write_lammps(sim, tmp_path)
    assert err.value.field == field
    assert not list(tmp_path.iterdir())


def test_line_walls_raise(tmp_path):
    sim = Exportable.build(granflow.load_scene("slope"))
    with pytest.raises(SceneError, match="LineWall has no LAMMPS equivalent"):
        write_lammps(sim, tmp_path)


def test_unknown_force_law_raises(small_hopper, tmp_path):
    class Sticky(granflow.ForceLaw):
        def __init__(self, k: float) -> None:
            self.k = k

        def add_forces(self, contacts) -> None:
            contacts.fn -= self.k * contacts.touch

    class Provider:
        @granflow.hookimpl
        def granflow_force_laws(self) -> dict[str, type]:
            return {"sticky": Sticky}

    manager = granflow.PluginManager()
    manager.register(Provider(), name="sticky-test")
    scene = small_hopper.with_overrides(**{"forces.sticky": {"k": 1.0}})
    sim = Exportable.build(scene, plugins=manager)
    with pytest.raises(SceneError, match="no LAMMPS") as err:
        write_lammps(sim, tmp_path)
    assert err.value.field == "forces.sticky"


# -- running LAMMPS (skipped where it is not importable) ----------------------------------------


def _lammps():
    try:
        import lammps
    except ImportError:
        return None
    args = ["-log", "none", "-screen", "none", "-nocite"]
    try:
        lammps.lammps(cmdargs=args).close()
        return lammps
    except OSError:
        mpi = Path(sys.prefix) / "lib" / "libmpi.so.12"
        if not mpi.exists():
            return None
        try:
            ctypes.CDLL(str(mpi), mode=ctypes.RTLD_GLOBAL)
            lammps.lammps(cmdargs=args).close()
        except OSError:
            return None
        return lammps


LAMMPS = _lammps()
needs_lammps = pytest.mark.skipif(LAMMPS is None, reason="LAMMPS is not importable")


def run_lammps(script: Path) -> dict[str, Any]:
    """Run an exported script; the free atoms' state by granflow id, the log's counts."""
    with contextlib.chdir(script.parent):
        lmp = LAMMPS.lammps(cmdargs=["-log", "log.lammps", "-screen", "none", "-nocite"])
        try:
            lmp.file(script.name)
            ids = np.array(lmp.numpy.extract_atom("id"), np.int64)
            x = np.array(lmp.numpy.extract_atom("x"))[:, :2]
            v = np.array(lmp.numpy.extract_atom("v"))[:, :2]
            m = np.array(lmp.numpy.extract_atom("rmass"))
            omega = np.array(lmp.numpy.extract_atom("omega"))
        finally:
            lmp.close()
        log = Path("log.lammps").read_text()
    order = np.argsort(ids)
    counts = [int(row.split()[2]) for row in re.findall(r"^\s+\d+\s+\S+\s+\d+\s*$", log, re.M)]
    left = int(re.search(r"^particles_left (\d+)$", log, re.M).group(1))
    return {
        "ids": ids[order],
        "pos": x[order, 0] + 1j * x[order, 1],
        "vel": v[order, 0] + 1j * v[order, 1],
        "mass": m[order],
        "omega": omega[order],
        "counts": counts,
        "left": left,
    }


def granflow_live(sim: granflow.Simulation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ids, pos, vel, _ = sim.state.live()
    order = np.argsort(ids)
    return ids[order] + sim.state.n_walls + 1, pos[order], vel[order]


@needs_lammps
def test_lammps_runs_small_hopper_and_keeps_every_particle(hopper_export):
    sim, info = hopper_export
    out = run_lammps(info.script)
    n = sim.state.n_alive
    assert out["left"] == n
    assert len(out["counts"]) == 11 and set(out["counts"]) == {n}
    free = out["ids"] > sim.state.n_walls
    assert free.sum() == n
    np.testing.assert_allclose(
        out["mass"][free], sim.state.mass[np.argsort(sim.state.ids)], rtol=1e-14
    )
    assert np.all(out["omega"] == 0)  # no rotation
    walls = ~free
    np.testing.assert_array_equal(out["pos"][walls], sim.state.pos_all[: sim.state.n_walls])


@needs_lammps
@pytest.mark.parametrize("clip", [False, True])
def test_lammps_matches_oblique_frictional_collision(tmp_path, clip):
    scene = granflow.load_scene("two_discs").with_overrides(
        **{
            "particles.positions": [[-0.545, 0.0], [0.545, 0.2]],
            "particles.diameters": [1.0, 1.15],
            "particles.velocities": [[0.5, 0.3], [-0.5, -0.3]],
            "forces.normal_dashpot": {"gamma": 800.0 if clip else 50.0, "clip": clip},
            "forces.viscous_shear": {"gamma_s": 20.0},
            "forces.cundall": {"k_s": 1000.0, "mu": 0.5},
        }
    )
    sim = granflow.Simulation(scene)
    info = export_lammps(Exportable.of(sim), tmp_path, steps=8000)
    sim.run(8000)
    out = run_lammps(info.script)
    ids, pos, vel = granflow_live(sim)
    np.testing.assert_array_equal(out["ids"], ids)
    assert abs(vel[0] - scene.table("particles")["velocities"][0][0]) > 0.1  # they collided
    np.testing.assert_allclose(out["pos"], pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out["vel"], vel, rtol=0, atol=1e-12)


@needs_lammps
@pytest.mark.parametrize("inertia", ["disc", "sphere"])
def test_lammps_matches_a_spinning_oblique_collision(tmp_path, inertia):
    """Both codes take the torque's lever arm r - xi/2 and the spin's share of the slip at
    r (pair granular's), and nve/sphere is velocity Verlet on the spins: the same to
    rounding."""
    scene = granflow.load_scene("two_discs").with_overrides(
        **{
            "particles.positions": [[-0.545, 0.0], [0.545, 0.2]],
            "particles.diameters": [1.0, 1.15],
            "particles.velocities": [[0.5, 0.3], [-0.5, -0.3]],
            "forces.normal_dashpot": {"gamma": 50.0},
            "forces.viscous_shear": {"gamma_s": 20.0},
            "forces.cundall": {"k_s": 1000.0, "mu": 0.5},
            "rotation": {"inertia": inertia},
        }
    )
    sim = granflow.Simulation(scene)
    sim.state.omega[:] = [3.0, -2.0]
    info = export_lammps(Exportable.of(sim), tmp_path, steps=8000)
    sim.run(8000)
    out = run_lammps(info.script)
    ids, pos, vel = granflow_live(sim)
    np.testing.assert_array_equal(out["ids"], ids)
    omega = sim.state.omega[np.argsort(sim.state.ids)]
    assert np.all(np.abs(omega - [3.0, -2.0]) > 0.2)  # the collision turned both
    np.testing.assert_allclose(out["pos"], pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out["vel"], vel, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out["omega"][:, 2], omega, rtol=0, atol=1e-12)


@needs_lammps
def test_lammps_follows_granflow_in_the_hopper_with_exact_types(small_hopper, tmp_path):
    sim = granflow.Simulation(small_hopper)
    info = export_lammps(Exportable.of(sim), tmp_path, steps=5000, kn_tolerance=0.0)
    sim.run(5000)  # the first particles leave from about step 4000
    out = run_lammps(info.script)
    ids, pos, vel = granflow_live(sim)
    assert sim.state.n_alive < small_hopper.table("particles")["count"]  # some left
    free = out["ids"] > sim.state.n_walls
    np.testing.assert_array_equal(out["ids"][free], ids)
    assert out["left"] == len(ids)
    np.testing.assert_allclose(out["pos"][free], pos, rtol=0, atol=1e-9)
    np.testing.assert_allclose(out["vel"][free], vel, rtol=0, atol=1e-7)
