"""Verification geometries (geometry.verification, read through validation.fea_run): tags,
measures, mesh size, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import skfem

from validation.fea_run import build_region


def _measure(region) -> float:
    m = region.mesh
    elem = {"MeshTri2": skfem.ElementTriP2, "MeshTet2": skfem.ElementTetP2,
            "MeshTri1": skfem.ElementTriP1, "MeshTet1": skfem.ElementTetP1}[type(m).__name__]
    return float(skfem.CellBasis(m, elem(), intorder=4).dx.sum())


def _mean_edge(region) -> float:
    m = region.mesh
    edges = m.facets if m.dim() == 2 else m.edges
    return float(np.linalg.norm(np.diff(m.p[:, edges], axis=1)[:, 0], axis=0).mean())


def test_thick_cylinder_quarter_ring():
    region = build_region("thick_cylinder", inner_radius_mm=5.0, outer_radius_mm=10.0,
                          size_mm=1.0)
    assert set(region.boundaries) == {"inner", "outer", "x0", "y0"}
    assert set(region.subdomains) == {"silicone"}
    assert _measure(region) == pytest.approx(np.pi * (100 - 25) / 4, rel=1e-5)
    m = region.mesh
    assert np.allclose(m.p[1, m.facets[:, region.boundaries["y0"]]], 0.0, atol=1e-12)
    assert 0.6 < _mean_edge(region) < 1.2


def test_thick_sphere_octant():
    region = build_region("thick_sphere", inner_radius_mm=5.0, outer_radius_mm=10.0,
                          size_mm=2.0)
    assert isinstance(region.mesh, skfem.MeshTet2)
    assert set(region.boundaries) == {"inner", "outer", "x0", "y0", "z0"}
    assert _measure(region) == pytest.approx(np.pi * (1000 - 125) / 6, rel=1e-3)
    m = region.mesh
    for axis, name in enumerate(("x0", "y0", "z0")):
        assert np.allclose(m.p[axis, m.facets[:, region.boundaries[name]]], 0.0, atol=1e-9)
    r = np.linalg.norm(m.p[:, m.facets[:, region.boundaries["outer"]]], axis=0)
    assert np.allclose(r, 10.0, atol=1e-9)
    # every boundary facet carries exactly one tag
    tagged = np.concatenate(list(region.boundaries.values()))
    assert np.array_equal(np.sort(tagged), np.sort(m.boundary_facets()))


def test_refinement_and_order():
    coarse = build_region("thick_cylinder", inner_radius_mm=5.0, outer_radius_mm=10.0,
                          size_mm=2.0)
    fine = build_region("thick_cylinder", inner_radius_mm=5.0, outer_radius_mm=10.0,
                        size_mm=1.0)
    ratio = fine.mesh.t.shape[1] / coarse.mesh.t.shape[1]
    assert 2.5 < ratio < 6.0  # about 4 in 2D when h halves
    linear = build_region("thick_cylinder", inner_radius_mm=5.0, outer_radius_mm=10.0,
                          size_mm=1.0, order=1)
    assert isinstance(linear.mesh, skfem.MeshTri1)


@pytest.mark.parametrize("lengths", [(1.0, 2.0, 0.5), (2.0, 1.0)])
def test_block_faces(lengths):
    region = build_region("block", lengths_mm=lengths, size_mm=0.5)
    axes = "xyz"[: len(lengths)]
    assert set(region.boundaries) == {f"{a}{s}" for a in axes for s in "01"}
    assert _measure(region) == pytest.approx(float(np.prod(lengths)), rel=1e-12)
    m = region.mesh
    for i, a in enumerate(axes):
        for side, value in (("0", 0.0), ("1", lengths[i])):
            x = m.p[i, m.facets[:, region.boundaries[a + side]]]
            assert np.allclose(x, value, atol=1e-12)


@pytest.mark.parametrize(
    "kind,params,match",
    [
        ("thick_cylinder", dict(inner_radius_mm=5, outer_radius_mm=4, size_mm=0.5),
         "outer_radius_mm = 4"),
        ("thick_cylinder", dict(inner_radius_mm=-5, outer_radius_mm=4, size_mm=0.5),
         "inner_radius_mm = -5"),
        ("thick_sphere", dict(inner_radius_mm=5, outer_radius_mm=10, size_mm=6.0),
         "size_mm = 6.0 is not allowed"),
        ("thick_sphere", dict(inner_radius_mm=5, outer_radius_mm=10, size_mm=1.0, order=3),
         "order = 3"),
        ("block", dict(lengths_mm=(1.0,), size_mm=0.5), "lengths_mm = "),
        ("block", dict(lengths_mm=(1.0, 0.0), size_mm=0.5), r"lengths_mm\[1\]"),
        ("torus", dict(), "geometry.kind = 'torus'"),
    ],
)
def test_bad_parameters_are_named(kind, params, match):
    with pytest.raises(ValueError, match=match):
        build_region(kind, **params)


@pytest.mark.parametrize(
    "lengths,mode",
    [((1.0, 1.0, 1.0), "uniaxial"), ((1.0, 1.0, 1.0), "equibiaxial"),
     ((1.0, 1.0, 1.0), "pure_shear"), ((1.0, 0.5), "pure_shear")],
)
def test_block_case_homogeneous_nominal_stress(lengths, mode):
    # the block case against the incompressible Yeoh homogeneous closed forms
    # P = 2 (l - l^-m) W1 (m = 2, 5, 3), computed here from W1 at the mode's I1
    from validation.cli.fea import case_from_dict as parse_case
    from validation.fea_run import run_case

    lam, c10, c20 = 1.3, 0.011, 0.0002
    case = parse_case({
        "geometry": {"kind": "block", "lengths_mm": list(lengths)},
        "mesh": {"size_mm": 0.5, "order": 2},
        "material": {"model": "yeoh", "c10_mpa": c10, "c20_mpa": c20, "incompressible": True},
        "load": {"mode": mode, "stretch": lam, "steps": 2},
    })
    result = run_case(case, None)
    i1, m = {"uniaxial": (lam**2 + 2 / lam, 2), "equibiaxial": (2 * lam**2 + lam**-4, 5),
             "pure_shear": (lam**2 + 1 + lam**-2, 3)}[mode]
    exact_kpa = 2 * (lam - lam**-m) * (c10 + 2 * c20 * (i1 - 3)) * 1000
    assert result["steps"][-1]["nominal_stress_kpa"] == pytest.approx(exact_kpa, rel=1e-6)
    assert result["error_vs_closed_form"]["rel_error"] < 1e-6


def test_mapped_quarter_ring_tags_measure_and_file_round_trip(tmp_path):
    from fea.mesh_io import read_msh
    from geometry.verification import mapped_ring_divisions

    params = {"inner_radius_mm": 5.0, "outer_radius_mm": 10.0, "size_mm": 2.0}
    n_r, n_t = mapped_ring_divisions(5.0, 10.0, 2.0)
    assert (n_r, n_t) == (3, 6)  # ceil(5 / 2), ceil(pi/4 * 15 / 2)
    path = tmp_path / "ring.msh"
    region = build_region("thick_cylinder", path=path, layout="mapped", **params)
    m = region.mesh
    assert isinstance(m, skfem.MeshTri2) and m.t.shape[1] == 2 * n_r * n_t
    assert set(region.boundaries) == {"inner", "outer", "x0", "y0"}
    assert {k: len(v) for k, v in region.boundaries.items()} == {
        "inner": n_t, "outer": n_t, "x0": n_r, "y0": n_r}
    # every node (mid-edge ones too) lies on its radius: the arcs are exact at the nodes
    radius = np.linalg.norm(m.doflocs, axis=0)
    assert radius.min() == pytest.approx(5.0, rel=1e-14)
    assert radius.max() == pytest.approx(10.0, rel=1e-14)
    inner_nodes = skfem.Basis(m, skfem.ElementTriP2()).get_dofs(
        region.boundaries["inner"]).flatten()
    assert inner_nodes.size == 2 * n_t + 1
    assert np.allclose(radius[inner_nodes], 5.0, rtol=1e-14)
    # quadratic arcs through 13 points: the area of the ring to ~1e-5 (not exact: polynomials)
    assert _measure(region) == pytest.approx(np.pi * (100 - 25) / 4, rel=1e-4)
    assert (skfem.CellBasis(m, skfem.ElementTriP2()).dx > 0).all()  # counter-clockwise cells
    again = read_msh(path)
    assert np.allclose(np.sort(again.mesh.doflocs[0]), np.sort(m.doflocs[0]), atol=1e-12)
    assert {k: len(v) for k, v in again.boundaries.items()} == {
        k: len(v) for k, v in region.boundaries.items()}
    linear = build_region("thick_cylinder", layout="mapped", order=1, **params)
    assert isinstance(linear.mesh, skfem.MeshTri1) and linear.mesh.p.shape[1] == 4 * 7


def test_mapped_layout_only_for_the_cylinder():
    with pytest.raises(ValueError, match=r"mesh\.layout = 'mapped' is not allowed"):
        build_region("thick_sphere", layout="mapped", inner_radius_mm=5.0,
                     outer_radius_mm=10.0, size_mm=2.0)
    with pytest.raises(ValueError, match=r"mesh\.layout = 'polar' is not allowed"):
        build_region("thick_cylinder", layout="polar", inner_radius_mm=5.0,
                     outer_radius_mm=10.0, size_mm=2.0)
