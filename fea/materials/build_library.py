"""Re-compute the material library ``fea/materials/data/library.json`` from the shipped data.

Run ``python -m fea.materials.build_library`` after changing a fit setting below; the test
``tests/fea/test_materials_library.py`` re-fits from the shipped CSVs and checks the stored
coefficients, so a stale JSON fails CI.

Fit settings (documented defaults; the paper names neither the silicone nor its coefficients):

- silicones (Soft Robotics Materials Database, uniaxial): second-order Yeoh (the paper's
  model, section V) over ``0 < strain <= 2.0`` (200 % engineering strain), a range typical of
  the wall strains of pneumatic silicone actuators (the paper gives no strain levels). Over
  this range every order-2 fit has R^2 >= 0.997 and passes the Drucker check for stretches
  1/3 ... 3, while three of the four third-order fits of the same points (all but Ecoflex
  00-10) lose Drucker stability inside that stretch range (equibiaxial, at 0.44 ... 2.84).
- Treloar's natural rubber: third-order Yeoh, uniaxial + equibiaxial + pure shear jointly over
  the whole data (strain <= 7), the classic check of a multi-mode fit.
- bulk modulus: none stored, i.e. incompressible (the solver's mixed u/p formulation). These
  silicones have ``K / mu0`` of order 1e4 to 1e5, so a compressible run should pass an explicit
  ``bulk_modulus_mpa`` (``dataclasses.replace(material, bulk_modulus_mpa=...)``).
- steel (spring coil): E = 200 GPa, nu = 0.3, nominal handbook values for spring steel.
"""

from __future__ import annotations

import json
from pathlib import Path

from fea.materials.fitting import fit_yeoh
from fea.materials.stability import check_stability
from fea.materials.testdata import read_test_data

DATA_DIR = Path(__file__).with_name("data")
LIBRARY_FILE = DATA_DIR / "library.json"

SRMD_SOURCE = (
    "Soft Robotics Materials Database: L. Marechal, L. Lindenroth et al., Soft Robotics 8(3), "
    "2021; uniaxial ASTM D412 die C"
)
SRMD_LICENSE = "ODbL 1.0 (database), DbCL 1.0 (contents); see data/README.md"

#: name -> (data file, strain_max, order, modes or None for all, description, source, license)
YEOH_FITS: dict[str, tuple[str, float, int, tuple[str, ...] | None, str, str, str]] = {
    "ecoflex-00-10": (
        "ecoflex_00-10.csv",
        2.0,
        2,
        None,
        "Smooth-On Ecoflex 00-10",
        SRMD_SOURCE,
        SRMD_LICENSE,
    ),
    "ecoflex-00-30": (
        "ecoflex_00-30.csv",
        2.0,
        2,
        None,
        "Smooth-On Ecoflex 00-30",
        SRMD_SOURCE,
        SRMD_LICENSE,
    ),
    "dragon-skin-10-medium": (
        "dragon_skin_10_medium.csv",
        2.0,
        2,
        None,
        "Smooth-On Dragon Skin 10 Medium",
        SRMD_SOURCE,
        SRMD_LICENSE,
    ),
    "dragon-skin-30": (
        "dragon_skin_30.csv",
        2.0,
        2,
        None,
        "Smooth-On Dragon Skin 30",
        SRMD_SOURCE,
        SRMD_LICENSE,
    ),
    "treloar-1944-rubber": (
        "treloar_1944.csv",
        7.0,
        3,
        None,
        "vulcanised natural rubber (Treloar 1944)",
        "L.R.G. Treloar, Trans. Faraday Soc. 40:59 (1944), doi:10.1039/tf9444000059",
        "published experimental data (1944)",
    ),
}

_COEFFICIENTS = ("c10_mpa", "c20_mpa", "c30_mpa")

#: Stretch range of the Drucker/tangent check recorded with each Yeoh entry.
STABILITY_RANGE = (1.0 / 3.0, 3.0)

STEEL = {
    "model": "linear_elastic",
    "description": "spring steel for the spring coil (nominal handbook values)",
    "youngs_modulus_mpa": 2.0e5,
    "poisson_ratio": 0.3,
    "source": "nominal values for carbon spring steel (E = 200 GPa, nu = 0.3)",
    "license": "-",
}


def build_entries() -> dict[str, dict]:
    """All library entries, the Yeoh ones fitted now from the CSVs in :data:`DATA_DIR`."""
    entries: dict[str, dict] = {}
    for name, (file, strain_max, order, modes, description, source, license_) in YEOH_FITS.items():
        data = read_test_data(DATA_DIR / file)
        fit = fit_yeoh(data, strain_max, order, modes)
        stability = check_stability(*fit.coefficients, *STABILITY_RANGE)
        entries[name] = {
            "model": "yeoh",
            "description": description,
            "c10_mpa": fit.c10_mpa,
            "c20_mpa": fit.c20_mpa,
            "c30_mpa": fit.c30_mpa,
            "bulk_modulus_mpa": None,
            "source": source,
            "source_file": file,
            "license": license_,
            "fit": {k: v for k, v in fit.as_dict().items() if k not in _COEFFICIENTS},
            "stability": stability.as_dict(),
        }
    entries["steel"] = dict(STEEL)
    return entries


def write_library() -> list[str]:
    """Write :data:`LIBRARY_FILE`; returns one summary line per Yeoh entry, then the path."""
    entries = build_entries()
    LIBRARY_FILE.write_text(json.dumps(entries, indent=2) + "\n", encoding="utf-8")
    lines = [
        f"{name}: C10={entry['c10_mpa']:.6g} C20={entry['c20_mpa']:.6g} "
        f"C30={entry['c30_mpa']:.6g} MPa, R2={entry['fit']['r2']:.5f}, "
        f"{entry['fit']['points']} points, stable={entry['stability']['stable']}"
        for name, entry in entries.items() if entry["model"] == "yeoh"
    ]
    return [*lines, f"wrote {LIBRARY_FILE}"]


if __name__ == "__main__":  # a maintainer's script, not a pasoro command
    import sys

    sys.stdout.write("\n".join(write_library()) + "\n")
