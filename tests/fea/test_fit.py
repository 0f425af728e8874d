"""Yeoh fitting and the test-data readers.

References: synthetic data from the closed forms (exact recovery), the textbook R^2 formula
evaluated by hand, hand-counted point selections, and published Yeoh fits of Treloar's data.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fea.materials.fitting import fit_yeoh, plot_fit, r_squared
from fea.materials.homogeneous import nominal_stress
from fea.materials.testdata import ModeCurve, TestData, read_test_data

DATA = resources.files("fea.materials").joinpath("data")
TRUE = (0.0123, 4.5e-4, -3.0e-6)


def _synthetic(modes: tuple[str, ...], coeffs: tuple, strain_hi: float = 3.0) -> TestData:
    curves = []
    for k, mode in enumerate(modes):
        lam = 1.0 + np.linspace(0.01, strain_hi, 40 + 7 * k)
        curves.append(ModeCurve(mode, lam, nominal_stress(mode, lam, *coeffs)))
    return TestData(tuple(curves), source="synthetic")


@pytest.mark.parametrize(
    "modes", [("uniaxial",), ("equibiaxial",), ("uniaxial", "equibiaxial", "pure_shear")]
)
@pytest.mark.parametrize("order", [2, 3])
def test_recovers_exact_coefficients(modes: tuple, order: int) -> None:
    coeffs = TRUE if order == 3 else (*TRUE[:2], 0.0)
    fit = fit_yeoh(_synthetic(modes, coeffs), strain_max=2.5, order=order)
    np.testing.assert_allclose(fit.coefficients, coeffs, rtol=1e-10, atol=1e-16)
    assert fit.r2 == pytest.approx(1.0, abs=1e-12)
    assert fit.rmse_mpa < 1e-12
    assert fit.modes == modes


def test_strain_max_is_honoured() -> None:
    """Points beyond strain_max (here deliberately wrong) must not change the fit."""
    lam = 1.0 + np.linspace(-0.2, 4.0, 211)
    stress = nominal_stress("uniaxial", lam, *TRUE)
    corrupted = np.where(lam - 1.0 > 1.5, 10.0 * stress, stress)
    corrupted = np.where(lam <= 1.0, -1.0, corrupted)  # compression / zero strain: excluded
    data = TestData((ModeCurve("uniaxial", lam, corrupted),), source="synthetic")
    fit = fit_yeoh(data, strain_max=1.5, order=3)
    np.testing.assert_allclose(fit.coefficients, TRUE, rtol=1e-9)
    strain = lam - 1.0
    expected = int(np.count_nonzero((strain > 0) & (strain <= 1.5)))
    assert fit.points == expected
    assert fit.strain_range[1] <= 1.5
    assert fit.strain_range[0] == pytest.approx(strain[strain > 0].min())


def test_r_squared_definition() -> None:
    rng = np.random.default_rng(7)
    lam = 1.0 + np.linspace(0.05, 2.0, 60)
    clean = nominal_stress("uniaxial", lam, *TRUE)
    noisy = clean + rng.normal(0.0, 0.002, lam.size)
    data = TestData((ModeCurve("uniaxial", lam, noisy),), source="noisy")
    fit = fit_yeoh(data, strain_max=2.0, order=2)
    predicted = nominal_stress("uniaxial", lam, *fit.coefficients)
    ss_res = sum((y - p) ** 2 for y, p in zip(noisy, predicted, strict=True))
    mean = sum(noisy) / len(noisy)
    ss_tot = sum((y - mean) ** 2 for y in noisy)
    assert fit.r2 == pytest.approx(1.0 - ss_res / ss_tot, rel=1e-12)
    assert fit.rmse_mpa == pytest.approx(np.sqrt(ss_res / len(noisy)), rel=1e-12)
    stretch_used, residual = fit.residuals_mpa["uniaxial"]
    np.testing.assert_allclose(stretch_used, lam)
    np.testing.assert_allclose(residual, noisy - predicted, atol=1e-15)
    assert fit.max_abs_residual_mpa == pytest.approx(np.max(np.abs(noisy - predicted)))
    assert 0.9 < fit.r2 < 1.0
    assert r_squared(np.array([1.0, 2.0, 3.0]), np.array([2.0, 2.0, 2.0])) == pytest.approx(0.0)
    # Ordinary least squares: no other coefficient vector has a smaller residual.
    for delta in ((1e-4, 0, 0), (0, 1e-5, 0), (-1e-4, 1e-5, 0)):
        other = nominal_stress("uniaxial", lam, *(np.array(fit.coefficients) + delta))
        assert np.sum((noisy - other) ** 2) > ss_res


def test_treloar_joint_fit_matches_published_yeoh_range() -> None:
    """Third-order Yeoh fits of Treloar's three modes in the literature give C10 ~ 0.17-0.19,
    C20 ~ -1e-3 to -2e-3 and C30 ~ 4e-5 to 6e-5 MPa (band from the task brief; the exact
    published values differ with digitisation and weighting, so the band is asserted, not a
    number)."""
    data = read_test_data(DATA.joinpath("treloar_1944.csv"))
    assert sorted(data.modes) == ["equibiaxial", "pure_shear", "uniaxial"]
    assert data.curve("uniaxial").stretch.size == 24
    fit = fit_yeoh(data, strain_max=7.0, order=3)
    assert fit.points == 24 + 16 + 13
    assert 0.17 <= fit.c10_mpa <= 0.19
    assert -2e-3 <= fit.c20_mpa <= -1e-3
    assert 4e-5 <= fit.c30_mpa <= 6e-5
    assert fit.r2 > 0.99
    assert set(fit.r2_per_mode) == {"uniaxial", "equibiaxial", "pure_shear"}


def test_srmd_reader_units_and_values() -> None:
    data = read_test_data(DATA.joinpath("ecoflex_00-30.csv"))
    assert data.file_format == "srmd"
    assert data.material == "EcoFlex30"
    assert data.metadata["Specimen Length (mm)"] == "33"
    curve = data.curve("uniaxial")
    # First data row: 0.3 s; 0.06795; 0.00149 MPa (strain is mm/mm: 450 mm/min * 0.3 s / 33 mm).
    assert curve.strain[0] == pytest.approx(0.06795)
    assert curve.strain[0] == pytest.approx(450 / 60 * 0.3 / 33, rel=0.01)
    assert curve.nominal_stress_mpa[0] == pytest.approx(0.00149)
    assert curve.stretch.size == 705


def _write_srmd(path: Path, strain_header: str, stress_header: str, rows: list[str]) -> Path:
    text = "PARAMETER;INFO;URL;;\nMaterial;Test;;;\n;;;;\n"
    text += f"Time (s);True Strain;True Stress (MPa);{strain_header};{stress_header}\n"
    path.write_text(text + "\n".join(rows) + "\n")
    return path


def test_srmd_reader_converts_percent_and_kpa(tmp_path: Path) -> None:
    f = _write_srmd(
        tmp_path / "x.csv",
        "Engineering Strain (%)",
        "Engineering Stress (kPa)",
        ["1;0;0;50;12.5", "2;0;0;100;30"],
    )
    curve = read_test_data(f).curve("uniaxial")
    np.testing.assert_allclose(curve.stretch, [1.5, 2.0])
    np.testing.assert_allclose(curve.nominal_stress_mpa, [0.0125, 0.030])


def test_long_format_with_strain_and_kpa(tmp_path: Path) -> None:
    f = tmp_path / "long.csv"
    lam = 1.0 + np.linspace(0.1, 1.0, 8)
    p = nominal_stress("pure_shear", lam, *TRUE) * 1e3
    f.write_text(
        "# comment\nmode,engineering_strain,nominal_stress_kpa\n"
        + "".join(f"pure_shear,{x - 1:.17g},{y:.17g}\n" for x, y in zip(lam, p, strict=True))
    )
    fit = fit_yeoh(read_test_data(f), strain_max=1.0, order=3)
    np.testing.assert_allclose(fit.coefficients, TRUE, rtol=1e-8)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("mode,stretch,force_n\nuniaxial,1.1,2\n", "nominal_stress_mpa"),
        ("mode,length,nominal_stress_mpa\nuniaxial,1.1,2\n", "'stretch' or 'engineering_strain'"),
        ("mode,stretch,nominal_stress_mpa\ntwist,1.1,2\n", "column 'mode': 'twist'"),
        ("mode,stretch,nominal_stress_mpa\nuniaxial,abc,2\n", r"column 'stretch': 'abc'"),
        (
            "PARAMETER;INFO\nTime (s);True Strain\n1;2\n",
            "no header row with a column 'Engineering Strain'",
        ),
        ("just text\n", "not a Soft Robotics Materials Database CSV"),
    ],
)
def test_bad_files_name_the_column(tmp_path: Path, content: str, message: str) -> None:
    f = tmp_path / "bad.csv"
    f.write_text(content)
    with pytest.raises(ValueError, match=message) as info:
        read_test_data(f)
    assert str(info.value).startswith(f"FILE = '{f}'")


def test_srmd_bad_stress_unit(tmp_path: Path) -> None:
    f = _write_srmd(
        tmp_path / "u.csv", "Engineering Strain", "Engineering Stress (bar)", ["1;0;0;0.5;1"]
    )
    with pytest.raises(ValueError, match=r"stress unit 'bar' unknown"):
        read_test_data(f)


def test_missing_file() -> None:
    with pytest.raises(ValueError, match="no such file"):
        read_test_data("/nonexistent/file.csv")


def test_fit_argument_errors() -> None:
    data = _synthetic(("uniaxial",), TRUE)
    with pytest.raises(ValueError, match=r"strain_max = 0\.001 is not allowed: it keeps 0 points"):
        fit_yeoh(data, strain_max=0.001)
    with pytest.raises(ValueError, match="strain_max = -1"):
        fit_yeoh(data, strain_max=-1)
    with pytest.raises(ValueError, match="order = 4"):
        fit_yeoh(data, strain_max=1.0, order=4)
    with pytest.raises(ValueError, match="mode = 'equibiaxial' is not allowed: synthetic has"):
        fit_yeoh(data, strain_max=1.0, modes=("equibiaxial",))


def test_png_is_written(tmp_path: Path) -> None:
    data = read_test_data(DATA.joinpath("treloar_1944.csv"))
    fit = fit_yeoh(data, strain_max=3.0, order=3)
    out = plot_fit(fit, data, tmp_path / "sub" / "fit.png")
    head = out.read_bytes()[:8]
    assert head == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 10_000


def test_neo_hooke_order_one_and_material() -> None:
    """Order 1 recovers a neo-Hookean C10; the fit builds a solver material."""
    data = _synthetic(("uniaxial", "pure_shear"), (0.05, 0.0, 0.0))
    fit = fit_yeoh(data, strain_max=2.0, order=1)
    assert fit.c10_mpa == pytest.approx(0.05, rel=1e-12)
    assert (fit.c20_mpa, fit.c30_mpa) == (0.0, 0.0)
    material = fit.material("nh", bulk_modulus_mpa=50.0)
    assert material.shear_modulus_mpa == pytest.approx(0.1)
    assert material.bulk_modulus_mpa == 50.0


@settings(max_examples=40, deadline=None)
@given(
    c10=st.floats(1e-3, 1.0),
    r20=st.floats(-0.05, 0.05),
    r30=st.floats(-1e-3, 1e-3),
    mode=st.sampled_from(["uniaxial", "equibiaxial", "pure_shear"]),
)
def test_recovery_property(c10: float, r20: float, r30: float, mode: str) -> None:
    """Any coefficients (stable or not) come back from noise-free data of any single mode."""
    coeffs = (c10, r20 * c10, r30 * c10)
    fit = fit_yeoh(_synthetic((mode,), coeffs, strain_hi=2.0), strain_max=2.0, order=3)
    np.testing.assert_allclose(fit.coefficients, coeffs, rtol=1e-8, atol=1e-11 * c10)
