#!/usr/bin/env python3
"""Compute the cruise ship's BEM database with Capytaine (optional ``hydro`` extra).

Radiation (added mass, damping) for sway, roll and yaw with their couplings, the infinite-frequency
added mass (for Cummins' equation), and the wave excitation (Froude-Krylov + diffraction,
complex amplitude per metre of wave amplitude) for a few wave directions, over 0.1..2.0 rad/s.
Written in NED body axes about the origin amidships at the waterline (see ``ship_sim.cruise.hydro``
for the layout and the conventions), with a JSON provenance file next to it.

Run once; the plant loads the file and does not need Capytaine::

    PYTHONPATH=src python scripts/compute_hydrodynamics.py --out config/hydro/cruise_ship_v1.npz
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from ship_base.config import read_yaml  # noqa: E402
from ship_sim.cruise.hull import HullParams  # noqa: E402
from ship_base.config import load  # noqa: E402
from ship_sim.cruise.hydro import DOFS, FORMAT_VERSION, save_database  # noqa: E402

# Capytaine axes: x forward, y to port, z up. NED body axes: y to starboard, z down. The map
# (x, y, z) -> (x, -y, -z) is a rotation by pi about x, so roll keeps its sign and sway/yaw flip.
NED_SIGN = np.array([-1.0, 1.0, -1.0])
CPT_DOFS = ("Sway", "Roll", "Yaw")


def build_mesh(hull: HullParams, n_stations: int, n_girth: int):
    """Capytaine mesh (port/starboard symmetric) of the wetted hull, in Capytaine axes."""
    import capytaine as cpt

    x, y, z = hull.surface_grid(n_stations, n_girth)
    # starboard half in NED -> Capytaine (y -> -y, z -> -z)
    verts = np.stack([x, -y, -z], axis=-1).reshape(-1, 3)
    ng = n_girth + 1
    i, j = np.meshgrid(np.arange(n_stations), np.arange(n_girth), indexing="ij")
    a = (i * ng + j).ravel()
    faces = np.stack([a, a + ng, a + ng + 1, a + 1], axis=-1)
    half = cpt.Mesh(vertices=verts, faces=faces, name="cruise_half")
    # outward normals point to -y (starboard) on this half at midship
    mid = np.argmin(np.abs(half.faces_centers[:, 0]) + np.abs(half.faces_centers[:, 2] + 0.5 * hull.draft))
    if half.faces_normals[mid, 1] > 0.0:
        half = cpt.Mesh(vertices=verts, faces=faces[:, ::-1], name="cruise_half")
    return cpt.ReflectionSymmetricMesh(half=half, plane="xOz", name="cruise_hull")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vessel", default=str(REPO / "config/vessels/cruise_ship.yaml"), help="vessel YAML whose 'hull' block defines the geometry")
    ap.add_argument("--out", default=str(REPO / "config/hydro/cruise_ship_v1.npz"), help="output .npz (a .json provenance is written next to it)")
    ap.add_argument("--stations", type=int, default=80, help="panels along the length (cosine spaced)")
    ap.add_argument("--girth", type=int, default=13, help="panels along the half girth, waterline to keel")
    ap.add_argument("--omega-min", type=float, default=0.1, help="lowest wave frequency [rad/s]")
    ap.add_argument("--omega-max", type=float, default=2.0, help="highest wave frequency [rad/s]")
    ap.add_argument("--n-omega", type=int, default=39, help="number of frequencies (evenly spaced)")
    ap.add_argument("--directions-deg", type=float, nargs="+", default=[30.0, 60.0, 90.0, 120.0, 150.0],
                    help="wave propagation directions relative to the bow, clockwise (NED) [deg]; 90 = beam sea from port")
    ap.add_argument("--no-lid", action="store_true", help="omit the waterline lid (shows the irregular frequencies)")
    args = ap.parse_args(argv)

    import capytaine as cpt

    data = read_yaml(args.vessel)
    hull = load(HullParams, data["hull"], f"{args.vessel}.hull")
    mesh = build_mesh(hull, args.stations, args.girth)
    lid = None if args.no_lid else mesh.generate_lid(z=0.0)  # exactly at the waterline: removes irregular frequencies
    body = cpt.FloatingBody(mesh=mesh, lid_mesh=lid, dofs=cpt.rigid_body_dofs(only=CPT_DOFS, rotation_center=(0.0, 0.0, 0.0)), name="cruise_ship")
    n_panels = int(mesh.nb_faces)
    print(f"hull {hull.geometry_hash}: {n_panels} hull panels, lid {0 if lid is None else lid.nb_faces}; mesh volume {mesh.volume:.0f} m^3 vs analytic {hull.volume:.0f} m^3")

    omega = np.linspace(args.omega_min, args.omega_max, args.n_omega)
    chi = np.deg2rad(np.asarray(args.directions_deg))
    rho = hull.water_density
    solver = cpt.BEMSolver()
    t0 = time.perf_counter()
    added = np.zeros((omega.size, 3, 3))
    damp = np.zeros((omega.size, 3, 3))
    fk = np.zeros((chi.size, omega.size, 3), dtype=complex)
    diff = np.zeros((chi.size, omega.size, 3), dtype=complex)
    for k, w in enumerate(omega):
        for j, dof in enumerate(CPT_DOFS):
            res = solver.solve(cpt.RadiationProblem(body=body, radiating_dof=dof, omega=w, rho=rho, g=9.81))
            for i, dof_i in enumerate(CPT_DOFS):
                added[k, i, j] = NED_SIGN[i] * NED_SIGN[j] * res.added_masses[dof_i]
                damp[k, i, j] = NED_SIGN[i] * NED_SIGN[j] * res.radiation_dampings[dof_i]
        for d, c in enumerate(chi):
            pb = cpt.DiffractionProblem(body=body, wave_direction=-c, omega=w, rho=rho, g=9.81)  # NED clockwise -> Capytaine counter-clockwise
            res = solver.solve(pb)
            fk_c = cpt.bem.airy_waves.froude_krylov_force(pb)
            for i, dof_i in enumerate(CPT_DOFS):
                # Capytaine's time factor is exp(-i w t); ours is exp(+i w t): conjugate.
                diff[d, k, i] = NED_SIGN[i] * np.conj(res.forces[dof_i])
                fk[d, k, i] = NED_SIGN[i] * np.conj(fk_c[dof_i])
        print(f"  omega {w:.3f} rad/s done ({time.perf_counter() - t0:.0f} s)", flush=True)
    added_inf = np.zeros((3, 3))
    for j, dof in enumerate(CPT_DOFS):
        res = solver.solve(cpt.RadiationProblem(body=body, radiating_dof=dof, omega=np.inf, rho=rho, g=9.81))
        for i, dof_i in enumerate(CPT_DOFS):
            added_inf[i, j] = NED_SIGN[i] * NED_SIGN[j] * res.added_masses[dof_i]
    elapsed = time.perf_counter() - t0

    out = Path(args.out)
    provenance = {
        "format_version": FORMAT_VERSION,
        "hull_hash": hull.geometry_hash,
        "hull": hull.geometry_dict(),
        "mass_t": hull.mass / 1e3,
        "mesh": {"hull_panels": n_panels, "lid_panels": 0 if lid is None else int(lid.nb_faces), "stations": args.stations,
                 "girth": args.girth, "symmetry": "xOz", "mesh_volume_m3": float(mesh.volume), "analytic_volume_m3": hull.volume},
        "capytaine_version": cpt.__version__,
        "python": platform.python_version(),
        "solver": str(solver),
        "water_depth": "infinite",
        "dofs": list(DOFS),
        "axes": "NED body axes, origin amidships on the centreplane at the waterline; moments about the origin",
        "time_convention": "Re(X exp(+i w t)); wave elevation at the origin eta = a cos(w t)",
        "wave_directions_deg": list(map(float, args.directions_deg)),
        "omega_rad_s": [float(omega[0]), float(omega[-1]), int(omega.size)],
        "solve_time_s": round(elapsed, 1),
        "command": "scripts/compute_hydrodynamics.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "date": time.strftime("%Y-%m-%d"),
    }
    save_database(out, omega=omega, added_mass=added, damping=damp, added_mass_inf=added_inf, directions=chi,
                  froude_krylov=fk, diffraction=diff, hull_hash=hull.geometry_hash, provenance=provenance)
    out.with_suffix(".json").write_text(json.dumps(provenance, indent=2) + "\n")
    print(f"wrote {out} and {out.with_suffix('.json')} in {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
