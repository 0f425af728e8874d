"""FEA against closed forms: inflated thick shells, the homogeneous modes, convergence order.

References (``fea.closed_form``, ``fea.materials.homogeneous``): the incompressible Yeoh
thick-walled cylinder (plane strain) and sphere under inner pressure, integrated from radial
equilibrium; the nominal stress ``P = 2 (l - l^-m) W1`` of the three homogeneous modes. The
FE inner stretch comes from the deformed cavity volume (the nodal mean radius is noisy).
"""

from __future__ import annotations

import math

import numpy as np

from validation.verify import fea_adapter as fa
from validation.verify.core import Check, Measurement, Skip

#: Inner stretch of the shipped examples (a/A = 1.5, large strain).
STRETCH = 1.5


def _max_stretch_error(run: fa.Inflation, shape: str, pressure_scale: float = 1.0
                       ) -> Measurement:
    """max over the steps of |l_FE - l_exact| / (l_exact - 1); the closed form is evaluated
    at ``pressure_scale`` times the step's pressure (1 except in tests of the check)."""
    if not run.converged:
        raise RuntimeError(f"the FE solve failed: {run.message}")
    errors = []
    for p, fe in zip(run.pressures_mpa, run.stretches, strict=True):
        exact = fa.closed_form_stretch(shape, p * pressure_scale)
        errors.append(abs(fe - exact) / (exact - 1.0))
    return Measurement(max(errors), f"a/A in [1, {run.stretches[-1]:.4g}]",
                       {"steps": len(errors), "dofs": run.dofs,
                        "final_stretch_fe": run.stretches[-1]})


def cylinder_check(size_mm: float = 2.0, tolerance: float = 5e-4, level: str = "quick",
                   pressure_scale: float = 1.0) -> Check:
    """Mapped plane-strain quarter ring against the closed form at every load step."""
    def measure() -> Measurement:
        p = fa.closed_form_pressure("cylinder", STRETCH)
        return _max_stretch_error(fa.cylinder_inflation(size_mm, p), "cylinder", pressure_scale)
    return Check(f"fea.cylinder.plane_strain.stretch_h{size_mm:g}",
                 f"plane-strain thick cylinder (A = 5, B = 10 mm, mapped P2, h = {size_mm:g} "
                 "mm) inflated to a/A = 1.5: inner stretch at every step, relative to a/A - 1",
                 "closed form", tolerance, measure, level=level)


def cylinder_equilibrium_check() -> Check:
    """Support reactions of the quarter ring balance the deformed pressure resultant p*a."""
    def measure() -> Measurement:
        p = fa.closed_form_pressure("cylinder", STRETCH)
        run = fa.cylinder_inflation(2.0, p)
        pa = run.pressures_mpa[-1] * run.stretches[-1] * fa.INNER_MM  # N per mm thickness
        fx, fy = -run.reactions["x0"][0], -run.reactions["y0"][1]
        return Measurement(max(abs(fx - pa), abs(fy - pa)) / pa, "",
                           {"p_times_a_n_per_mm": pa, "reaction_x0": fx, "reaction_y0": fy})
    return Check("fea.cylinder.plane_strain.equilibrium",
                 "reactions on the symmetry lines of the inflated quarter ring equal the x and "
                 "y resultants p*a of the follower pressure on the deformed inner arc",
                 "conservation law", 2e-4, measure)


def sphere_check(size_mm: float = 2.5, tolerance: float = 1e-2, level: str = "quick") -> Check:
    """3D octant shell (gmsh tetra10) against the closed form."""
    def measure() -> Measurement:
        p = fa.closed_form_pressure("sphere", STRETCH)
        return _max_stretch_error(fa.sphere_inflation(size_mm, p), "sphere")
    return Check(f"fea.sphere.3d.stretch_h{size_mm:g}",
                 f"3D thick sphere octant (A = 5, B = 10 mm, tetra10, h = {size_mm:g} mm) "
                 "inflated to a/A = 1.5: inner stretch at every step, relative to a/A - 1",
                 "closed form", tolerance, measure, level=level)


def axisymmetric_sphere_check(nr: int = 4, nt: int = 8, tolerance: float = 1e-3,
                              level: str = "quick") -> Check:
    """Axisymmetric hemispherical shell against the sphere's closed form."""
    def measure() -> Measurement:
        p = fa.closed_form_pressure("sphere", STRETCH)
        return _max_stretch_error(fa.axisymmetric_sphere_inflation(nr, nt, p), "sphere")
    return Check(f"fea.sphere.axisymmetric.stretch_{nr}x{nt}",
                 f"axisymmetric thick sphere (mapped P2 meridian, {nr} x {nt} cells) inflated "
                 "to a/A = 1.5: inner stretch at every step, relative to a/A - 1",
                 "closed form", tolerance, measure, level=level)


def convergence_order_check(sizes_mm: tuple[float, ...] = (2.0, 1.4, 1.0),
                            tolerance: float = 2.5, level: str = "quick", suffix: str = ""
                            ) -> Check:
    """Observed order of the inner-stretch error on gmsh quarter rings (P2: about 4)."""
    def measure() -> Measurement:
        p = fa.closed_form_pressure("cylinder", STRETCH)
        exact = fa.closed_form_stretch("cylinder", p)
        area = math.pi * (fa.OUTER_MM**2 - fa.INNER_MM**2) / 4.0
        h, err = [], []
        for size in sizes_mm:
            run = fa.cylinder_inflation(size, p, 4, "unstructured")
            if not run.converged:
                raise RuntimeError(f"h = {size} mm: {run.message}")
            h.append(math.sqrt(area / run.elements))
            err.append(abs(run.stretches[-1] - exact))
        slope = float(np.polyfit(np.log(h), np.log(err), 1)[0])
        return Measurement(slope, f"h in [{min(h):.3g}, {max(h):.3g}] mm",
                           {"h_mm": h, "abs_errors": err})
    return Check(f"fea.cylinder.plane_strain.convergence_order{suffix}",
                 "observed order of the inner-stretch error under refinement "
                 f"(gmsh sizes {', '.join(f'{s:g}' for s in sizes_mm)} mm; P2 functional: ~4)",
                 "closed form", tolerance, measure, compare=">=", level=level)


def axisymmetric_order_check(levels: tuple[tuple[int, int], ...] = ((2, 4), (4, 8), (8, 16)),
                             tolerance: float = 2.5) -> Check:
    """Observed order of the sphere's stretch error on mapped axisymmetric meridians."""
    def measure() -> Measurement:
        p = fa.closed_form_pressure("sphere", STRETCH)
        exact = fa.closed_form_stretch("sphere", p)
        h, err = [], []
        for nr, nt in levels:
            run = fa.axisymmetric_sphere_inflation(nr, nt, p)
            if not run.converged:
                raise RuntimeError(f"{nr} x {nt}: {run.message}")
            h.append((fa.OUTER_MM - fa.INNER_MM) / nr)
            err.append(abs(run.stretches[-1] - exact))
        slope = float(np.polyfit(np.log(h), np.log(err), 1)[0])
        return Measurement(slope, f"radial h in [{min(h):.3g}, {max(h):.3g}] mm",
                           {"h_mm": h, "abs_errors": err})
    return Check("fea.sphere.axisymmetric.convergence_order",
                 "observed order of the axisymmetric sphere's inner-stretch error under uniform "
                 "refinement of the mapped meridian (P2: ~4)", "closed form", tolerance,
                 measure, compare=">=")


#: Mode -> (stretch, exponent m of P = 2 (l - l^-m) W1, stretches of the path).
MODE_PATHS = {
    "uniaxial": (1.8, 2, lambda lam: (lam, lam**-0.5, lam**-0.5)),
    "equibiaxial": (1.4, 5, lambda lam: (lam, lam, lam**-2)),
    "pure_shear": (1.6, 3, lambda lam: (lam, 1.0, 1.0 / lam)),
}


def homogeneous_check(mode: str) -> Check:
    """FE nominal stress of a homogeneously stretched cube against the closed form."""
    lam = MODE_PATHS[mode][0]

    def measure() -> Measurement:
        fe = fa.block_state(mode, lam)
        exact = fa.homogeneous_nominal_stress(mode, lam, fa.C10, fa.C20, 3e-6)
        return Measurement(abs(fe.nominal_stress_mpa - exact) / abs(exact), f"stretch {lam}",
                           {"fe_mpa": fe.nominal_stress_mpa, "closed_form_mpa": exact})
    return Check(f"fea.homogeneous.{mode}.nominal_stress",
                 f"{mode.replace('_', ' ')} of a unit cube (P2/P1 mixed, incompressible Yeoh) "
                 f"at stretch {lam}: reaction on the stretched face = nominal stress",
                 "closed form", 1e-6, measure)


def homogeneous_pressure_check(mode: str = "uniaxial") -> Check:
    """The mixed pressure field is uniform and equals the closed-form hydrostatic pressure."""
    lam, _m, path = MODE_PATHS[mode]

    def measure() -> Measurement:
        fe = fa.block_state(mode, lam)
        s = np.array(path(lam))
        i1 = float(np.sum(s**2))
        w1 = fa.C10 + 2 * fa.C20 * (i1 - 3) + 3 * 3e-6 * (i1 - 3) ** 2
        exact = 2 * w1 * (s[2] ** 2 - i1 / 3)  # from the traction-free direction 3
        worst = max(abs(fe.pressure_min_mpa - exact), abs(fe.pressure_max_mpa - exact))
        return Measurement(worst / abs(exact), f"stretch {lam}",
                           {"fe_min_mpa": fe.pressure_min_mpa, "fe_max_mpa": fe.pressure_max_mpa,
                            "closed_form_mpa": exact})
    return Check(f"fea.homogeneous.{mode}.pressure_field",
                 "the mixed hydrostatic pressure of the homogeneous state is uniform and equals "
                 "2 W1 (l_free^2 - I1/3)", "closed form", 1e-6, measure)


def capped_tube_check(tolerance: float = 2e-3, cap_load_scale: float = 1.0) -> Check:
    """Closed-end tube with a free rigid cap against Rivlin's closed-end solution."""
    def measure() -> Measurement:
        run = fa.capped_tube(cap_load_scale=cap_load_scale)
        if not run.converged:
            raise RuntimeError(f"the FE solve failed: {run.message}")
        axial = abs(run.axial_stretch_fe - run.axial_stretch_exact) / (
            run.axial_stretch_exact - 1.0)
        inner = abs(run.inner_stretch_fe - run.inner_stretch_exact) / (
            run.inner_stretch_exact - 1.0)
        return Measurement(max(axial, inner), f"p = 10 kPa, lambda_z = {run.axial_stretch_fe:.5g}",
                           {"axial_stretch_fe": run.axial_stretch_fe,
                            "axial_stretch_rivlin": run.axial_stretch_exact,
                            "inner_stretch_fe": run.inner_stretch_fe,
                            "inner_stretch_rivlin": run.inner_stretch_exact,
                            "cap_residual_force_n": run.cap_residual_force_n,
                            "cap_load_n": run.cap_force_n})
    return Check("fea.tube.axisymmetric.rigid_cap",
                 "closed-end thick tube (A = 5, B = 10, L = 10 mm) with a free rigid cap under "
                 "10 kPa and the cap load p pi a^2: axial and inner stretch relative to "
                 "lambda - 1 (Rivlin's closed-end solution)", "closed form", tolerance, measure)


def felupe_check(tolerance: float = 1e-4, level: str = "full") -> Check:
    """pasoro and FElupe (an independent FE code, quad9 u/p/J) on the same quarter ring."""
    def measure() -> Measurement:
        other = fa.felupe_cylinder_stretch()
        if other is None:
            raise Skip("FElupe is not installed (pip install '.[bench]')")
        stretch_felupe, p = other
        ours = fa.cylinder_inflation(2.0, p)
        if not ours.converged:
            raise RuntimeError(f"the FE solve failed: {ours.message}")
        diff = abs(ours.stretches[-1] - stretch_felupe) / (stretch_felupe - 1.0)
        return Measurement(diff, f"a/A = {stretch_felupe:.4g}", {
            "pasoro": ours.stretches[-1], "felupe": stretch_felupe,
            "closed_form": fa.closed_form_stretch("cylinder", p)})
    return Check("fea.cylinder.plane_strain.felupe_agreement",
                 "inner stretch of the inflated quarter ring: pasoro (P2/P1 triangles) vs FElupe "
                 "(quad9, u/p/J) at the same pressure, relative to a/A - 1",
                 "independent library", tolerance, measure, level=level)


def checks() -> list[Check]:
    """This group's catalogue (quick and full)."""
    return [
        cylinder_check(2.0),
        cylinder_check(1.0, tolerance=1e-4, level="full"),
        cylinder_equilibrium_check(),
        axisymmetric_sphere_check(),
        axisymmetric_sphere_check(8, 16, tolerance=1e-4, level="full"),
        axisymmetric_order_check(),
        sphere_check(2.5),
        sphere_check(1.25, tolerance=3e-3, level="full"),
        convergence_order_check(),
        convergence_order_check((1.4, 1.0, 0.7), level="full", suffix="_fine"),
        *(homogeneous_check(m) for m in MODE_PATHS),
        homogeneous_pressure_check("uniaxial"),
        capped_tube_check(),
        felupe_check(),
    ]
