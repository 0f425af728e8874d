"""The FAU's spring coil, embedded vs meshed: the acceptance study of ``fea.embedded``.

Two axisymmetric FAU models, the same (r, z) profile and the same mesh sizing:

* reference: the coil's wire sections meshed as steel disks (``geometry.mesh.
  build_axisymmetric_model``, 8 elements around each wire);
* embedded: the profile without the wire holes, each wire section a hoop ring
  (``fea.embedded``, area pi d^2 / 4 at the section's centre).

Both are inflated 0 -> ``pressure_kpa`` (Dragon Skin 10 Medium, incompressible; steel E = 200 GPa),
base fixed, top free. Reported per pressure: the elongation (area-weighted mean axial
displacement of ``top``) and the radial bulge (max radial displacement of the outer wall,
the untagged boundary), and their relative differences.

Run: ``python -m validation.studies.coil_embedded [--size-mm 1.0] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from fea.embedded import Reinforcement
from fea.job import Job
from fea.materials.library import get_material
from fea.mesh_io import read_msh
from fea.problem import Fixed, Pressure, Problem, Region
from fea.solve import solve
from geometry import mesh as gmesh
from geometry import profile, solids
from geometry.parameters import FAEParameters

SILICONE = "dragon-skin-10-medium"
#: admissible pointwise J = det F (wider than fea.job's default, see run_model)
DET_F_RANGE = (0.01, 100.0)


def embedded_axisym_model(fae: FAEParameters):
    """The FAU/FAE (r, z) profile without wire holes (``geometry.mesh``'s silicone-only
    model), plus a 0-dimensional physical group ``coil``: one point per wire section centre.
    Call inside a gmsh session."""
    import gmsh

    built = gmesh.build_axisymmetric_model(fae, coil=False)
    geo = gmsh.model.geo
    centres = [geo.addPoint(float(r), float(z), 0.0)
               for r, z in profile.coil_sections(fae.fau, fae.layers)]
    geo.synchronize()
    gmsh.model.addPhysicalGroup(0, centres, name="coil")
    return built


def write_meshes(fae: FAEParameters, size_mm: float, out: Path) -> tuple[Path, Path]:
    """(meshed-ring reference, embedded) axisymmetric ``.msh`` files in ``out``."""
    paths = []
    for name, builder in (("reference", gmesh.build_axisymmetric_model),
                          ("embedded", embedded_axisym_model)):
        with solids.gmsh_session():
            built = builder(fae)
            gmesh.apply_mesh_size(built, size_mm, 2, dim=2)
            gmesh.generate(built, 2, out / f"fau_{name}.msh")
        paths.append(out / f"fau_{name}.msh")
    return paths[0], paths[1]


def outer_facets(region: Region) -> np.ndarray:
    """Boundary facets of no tag: the outer wall of the profile."""
    tagged = np.concatenate([np.asarray(v) for v in region.boundaries.values()])
    bf = region.mesh.boundary_facets()
    return bf[~np.isin(bf, tagged)]


def measures(region: Region, basis_u, u: np.ndarray) -> tuple[float, float]:
    """(elongation: Pappus-area-weighted mean u_z of ``top``; bulge: max u_r of the outer
    wall's nodes), mm."""
    mesh = region.mesh
    ur, uz = u[0::2], u[1::2]
    f = mesh.facets[:, region.boundaries["top"]]
    a, b = mesh.p[:, f[0]], mesh.p[:, f[1]]
    w = 0.5 * (a[0] + b[0]) * np.linalg.norm(b - a, axis=0)
    nodes_z = 0.5 * (uz[f[0]] + uz[f[1]])  # vertex nodes come first in the P2 numbering
    elongation = float(np.sum(w * nodes_z) / np.sum(w))
    of = np.unique(mesh.facets[:, outer_facets(region)])
    return elongation, float(np.max(ur[of]))


def run_model(path: Path, embedded: bool, pressure_kpa: float, steps: int,
              fae: FAEParameters, spread: float = 1.0) -> dict[str, Any]:
    region = read_msh(path, analysis="axisymmetric")
    silicone = get_material(SILICONE)
    steel = get_material("steel")
    materials = {"*": silicone}
    reinforcements = []
    if embedded:
        d = fae.fau.wire_diameter_mm
        reinforcements = [Reinforcement("coil", math.pi * d * d / 4, steel.youngs_modulus_mpa,
                                        section_radius_mm=spread * d / 2)]
    else:
        materials = {"silicone": silicone, "coil": steel}
    problem = Problem(
        region=region, materials=materials,
        constraints=[Fixed("base", (0, 1)), Fixed("axis", (0,))],
        loads=[Pressure("cavity_L1", pressure_kpa / 1000.0)],
        reinforcements=reinforcements,
    )
    t0 = time.perf_counter()
    # the meshed wire's neighbours reach a pointwise J < 0.1 near 30 kPa (quadrature-point J
    # of the mixed form; the element means stay ~1): admit it, for both models alike
    sol = solve(problem, Job(steps=steps, det_f_range=DET_F_RANGE))
    wall = time.perf_counter() - t0
    rows = []
    for st in sol.steps:
        e, bulge = measures(region, sol.basis_u, st.u)
        rows.append({"pressure_kpa": st.pressures_mpa["cavity_L1"] * 1000.0,
                     "elongation_mm": e, "bulge_mm": bulge})
    return {"converged": sol.converged, "message": sol.message, "dofs": sol.dofs,
            "elements": int(region.mesh.nelements), "iterations": sol.newton_iterations_total,
            "wall_s": wall, "steps": rows}


def compare(size_mm: float = 1.0, pressure_kpa: float = 45.0, steps: int = 9,
            workdir: Path | None = None, embedded_size_mm: float | None = None,
            spread: float = 1.0) -> dict[str, Any]:
    """Run both models and compare them at the reference's converged pressures
    (``embedded_size_mm``: the embedded model's mesh size, default ``size_mm``; ``spread``:
    the section radius of the rings in wire radii, 0 for centre rings)."""
    fae = FAEParameters(layers=1)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(workdir or tmp)
        ref_path, emb_path = write_meshes(fae, size_mm, out)
        if embedded_size_mm is not None and embedded_size_mm != size_mm:
            sub = out / "embedded"
            sub.mkdir(exist_ok=True)
            emb_path = write_meshes(fae, embedded_size_mm, sub)[1]
        ref = run_model(ref_path, False, pressure_kpa, steps, fae)
        emb = run_model(emb_path, True, pressure_kpa, steps, fae, spread)
    rows = []
    pe = [r["pressure_kpa"] for r in emb["steps"]]
    for r in ref["steps"]:
        if not pe or r["pressure_kpa"] > max(pe) + 1e-9:
            continue
        row = {"pressure_kpa": r["pressure_kpa"]}
        for k in ("elongation_mm", "bulge_mm"):
            e = float(np.interp(r["pressure_kpa"], [0.0, *pe],
                                [0.0, *[x[k] for x in emb["steps"]]]))
            row[f"{k}_reference"] = r[k]
            row[f"{k}_embedded"] = e
            row[f"{k}_difference"] = e / r[k] - 1.0
        rows.append(row)
    worst = {k: max((abs(r[f"{k}_difference"]) for r in rows), default=math.nan)
             for k in ("elongation_mm", "bulge_mm")}
    return {"size_mm": size_mm, "embedded_size_mm": embedded_size_mm or size_mm,
            "section_radius_wire_radii": spread, "reference": ref, "embedded": emb,
            "comparison": rows,
            "max_abs_difference": worst}


def _plain(value: Any) -> Any:
    """JSON for numpy scalars."""
    return value.item() if isinstance(value, np.generic) else str(value)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation.studies.coil_embedded")
    ap.add_argument("--size-mm", type=float, default=1.0)
    ap.add_argument("--pressure-kpa", type=float, default=45.0)
    ap.add_argument("--steps", type=int, default=9)
    ap.add_argument("--embedded-size-mm", type=float, default=None)
    ap.add_argument("--spread", type=float, default=1.0,
                    help="ring section radius in wire radii (0: centre rings only)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    res = compare(args.size_mm, args.pressure_kpa, args.steps,
                  embedded_size_mm=args.embedded_size_mm, spread=args.spread)
    if args.json:
        print(json.dumps(res, indent=1, default=_plain))
        return 0
    for name in ("reference", "embedded"):
        m = res[name]
        print(f"{name}: {m['dofs']} DOFs, {m['elements']} elements, {m['iterations']} "
              f"iterations, {m['wall_s']:.1f} s, {m['message']}")
    print("p_kPa  dL_ref  dL_emb   diff   bulge_ref bulge_emb  diff")
    for r in res["comparison"]:
        print(f"{r['pressure_kpa']:5.1f} {r['elongation_mm_reference']:7.3f} "
              f"{r['elongation_mm_embedded']:7.3f} {100 * r['elongation_mm_difference']:+6.2f}% "
              f"{r['bulge_mm_reference']:8.3f} {r['bulge_mm_embedded']:8.3f} "
              f"{100 * r['bulge_mm_difference']:+6.2f}%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
