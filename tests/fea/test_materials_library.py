"""Material library: stored coefficients re-computed from the shipped data, provenance, lookup."""

from __future__ import annotations

from importlib import resources

import pytest

from fea.materials import LinearElasticMaterial, YeohMaterial
from fea.materials.fitting import fit_yeoh
from fea.materials.library import available_materials, get_material, library_entry
from fea.materials.stability import check_stability
from fea.materials.testdata import read_test_data

DATA = resources.files("fea.materials").joinpath("data")
SILICONES = ("ecoflex-00-10", "ecoflex-00-30", "dragon-skin-10-medium", "dragon-skin-30")
YEOH = (*SILICONES, "treloar-1944-rubber")


def test_names() -> None:
    assert set(available_materials()) == {*YEOH, "steel"}


@pytest.mark.parametrize("name", YEOH)
def test_stored_fit_is_reproduced_from_shipped_csv(name: str) -> None:
    entry = library_entry(name)
    meta = entry["fit"]
    data = read_test_data(DATA.joinpath(entry["source_file"]))
    fit = fit_yeoh(data, meta["strain_max"], meta["order"], tuple(meta["modes"]))
    for key, value in zip(("c10_mpa", "c20_mpa", "c30_mpa"), fit.coefficients, strict=True):
        assert entry[key] == pytest.approx(value, rel=1e-9, abs=1e-15), key
    assert meta["points"] == fit.points
    assert meta["r2"] == pytest.approx(fit.r2, rel=1e-9)
    assert meta["strain_range"] == pytest.approx(list(fit.strain_range))
    assert meta["source"] == entry["source_file"]


@pytest.mark.parametrize("name", SILICONES)
def test_silicone_entries_documented_defaults(name: str) -> None:
    entry = library_entry(name)
    assert entry["fit"]["order"] == 2  # the paper's second-order Yeoh
    assert entry["fit"]["strain_max"] == 2.0
    assert entry["fit"]["r2"] > 0.99
    assert "ODbL" in entry["license"]
    material = get_material(name)
    assert isinstance(material, YeohMaterial)
    assert material.incompressible
    assert material.c30_mpa == 0.0
    # The stored stability verdict is re-checked, and it holds over the fitted range.
    lo, hi = entry["stability"]["stretch_range"]
    assert check_stability(*(material.c10_mpa, material.c20_mpa, 0.0), lo, hi).stable
    assert entry["stability"]["stable"]


def test_stiffness_ordering_of_silicones() -> None:
    """Shore 00-10 < 00-30 < A10 < A30."""
    c10 = [get_material(n).c10_mpa for n in SILICONES]
    assert c10 == sorted(c10)


def test_steel() -> None:
    steel = get_material("Steel")
    assert isinstance(steel, LinearElasticMaterial)
    assert steel.youngs_modulus_mpa == 2.0e5
    assert steel.poisson_ratio == 0.3


def test_lookup_is_forgiving_and_errors_list_names() -> None:
    assert get_material("Dragon Skin 30") == get_material("dragon_skin_30")
    with pytest.raises(
        ValueError, match=r"material = 'unobtainium' is not allowed: .*ecoflex-00-30.*steel"
    ):
        get_material("unobtainium")


def test_shipped_data_carries_attribution() -> None:
    readme = DATA.joinpath("README.md").read_text("utf-8")
    assert "Open Database License" in readme
    assert "Marechal" in readme
    assert "Open Database License" in DATA.joinpath("LICENSE-source.md").read_text("utf-8")
    for name in YEOH:
        assert DATA.joinpath(library_entry(name)["source_file"]).is_file()


@pytest.mark.parametrize("name", ["ecoflex-00-30", "dragon-skin-10-medium", "dragon-skin-30"])
def test_third_order_fits_of_the_same_points_are_drucker_unstable(name: str) -> None:
    """Why the library keeps order 2 (README): order 3 over the same range loses stability."""
    entry = library_entry(name)
    data = read_test_data(DATA.joinpath(entry["source_file"]))
    fit = fit_yeoh(data, entry["fit"]["strain_max"], 3)
    report = check_stability(*fit.coefficients, *entry["stability"]["stretch_range"])
    assert report.first_unstable("equibiaxial", "drucker") is not None
