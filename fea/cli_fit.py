"""``pasoro fea fit-material``: fit Yeoh coefficients to a stress-strain test file.

Registered into the ``fea`` group by ``fea/cli.py`` through :func:`register_fit`.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

MODE_CHOICES = ("uniaxial", "equibiaxial", "pure_shear")

#: Parameter names used by the library functions -> the flags of this command.
_FLAGS = {"strain_max": "--strain-max", "order": "--order", "mode": "--mode"}


def register_fit(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add the ``fit-material`` sub-command to the ``fea`` group."""
    p = group.add_parser(
        "fit-material",
        parents=[common],
        help="fit Yeoh C10, C20 (C30) in MPa to a stress-strain CSV by linear least squares",
        description=(
            "Fit an incompressible Yeoh model (C10, C20, optionally C30, in MPa) to nominal "
            "(engineering) stress data by ordinary linear least squares over "
            "0 < strain <= --strain-max. FILE is a Soft Robotics Materials Database CSV "
            "(';'-separated, 'Engineering Strain' and 'Engineering Stress (MPa)' columns, "
            "uniaxial) or the long format 'mode,stretch,nominal_stress_mpa' (e.g. Treloar "
            "1944; uniaxial, equibiaxial and pure_shear rows are fitted jointly). Reports R^2, "
            "residuals, the strain range used, and a Drucker stability check."
        ),
    )
    p.add_argument(
        "file",
        metavar="FILE",
        help="test data CSV (see above), or a library name (e.g. dragon-skin-30) to re-fit "
        "the data shipped with pasoro",
    )
    p.add_argument(
        "--strain-max",
        type=float,
        required=True,
        metavar="X",
        help="largest engineering strain used in the fit (-, e.g. 2.0 for 200 %%), > 0",
    )
    p.add_argument("--order", type=int, default=2, choices=(1, 2, 3), help="Yeoh order (default 2)")
    p.add_argument(
        "--mode",
        action="append",
        choices=MODE_CHOICES,
        help="mode(s) to fit, repeatable (default: every mode in FILE)",
    )
    p.add_argument("--png", metavar="OUT", help="write a PNG of the data against the fit")
    p.add_argument(
        "--residuals",
        action="store_true",
        help="also print, per mode, the stretch and residual (data - fit, MPa) of each fit point",
    )
    p.add_argument(
        "--stability-range",
        type=float,
        nargs=2,
        metavar=("MIN", "MAX"),
        help="stretch range (-) of the Drucker check (default 1/(1+X) ... 1+X)",
    )
    p.set_defaults(handler=fit_material_command)


def _as_flag_error(exc: ValueError) -> ValueError:
    """Rename a library parameter at the start of the message to this command's flag."""
    text = str(exc)
    for name, flag in _FLAGS.items():
        if text.startswith(f"{name} = "):
            return ValueError(flag + text[len(name) :])
    return exc


def _resolve_file(file: str) -> Path:
    """``file`` itself if it exists, else the shipped data of the library entry so named."""
    path = Path(file)
    if path.exists():
        return path
    from fea.materials.library import available_materials, normalize_name, source_data_path

    if normalize_name(file) in available_materials():
        try:
            return source_data_path(file)
        except ValueError:
            pass
    return path  # the reader reports "no such file", naming FILE


def fit_material_command(args: argparse.Namespace) -> dict:
    """Handler of ``pasoro fea fit-material``; returns the fit summary (MPa, -)."""
    strain_max = args.strain_max
    if not (math.isfinite(strain_max) and strain_max > 0.0):
        raise ValueError(f"--strain-max = {strain_max!r} is not allowed: a finite number > 0")
    if args.stability_range is not None:
        lo, hi = args.stability_range
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
            raise ValueError(
                f"--stability-range = {lo!r} {hi!r} is not allowed: 0 < MIN < MAX, finite"
            )
    else:
        lo, hi = 1.0 / (1.0 + strain_max), 1.0 + strain_max

    from fea.materials.fitting import fit_yeoh, plot_fit
    from fea.materials.stability import check_stability
    from fea.materials.testdata import read_test_data

    path = _resolve_file(args.file)
    data = read_test_data(path)
    modes = tuple(dict.fromkeys(args.mode)) if args.mode else None
    try:
        fit = fit_yeoh(data, strain_max, args.order, modes)
    except ValueError as exc:
        raise _as_flag_error(exc) from None
    result = {"file": str(path), "format": data.file_format, "material": data.material}
    result.update(fit.as_dict())
    stability = check_stability(*fit.coefficients, lo, hi, name=data.material or data.source)
    result["stability"] = stability.as_dict()
    if args.residuals:
        result["residuals_mpa"] = {
            mode: {"stretch": stretch, "residual_mpa": residual}
            for mode, (stretch, residual) in fit.residuals_mpa.items()
        }
    if args.png:
        result["png"] = str(plot_fit(fit, data, args.png))
    return result
