"""``pasoro fea ...``: the edge of the ``fea`` package.

- ``pasoro fea run CASE.toml --out DIR [--json]``: solve a case file (``fea.case``, run by
  ``validation.fea_run``).
- ``pasoro fea bench [--quick] [--json]``: the pasoro-vs-FElupe benchmark (``fea.benchmark``).
- ``pasoro fea fit-material FILE --strain-max X ...``: Yeoh fitting (``fea.materials``).

Paths are checked before any work (``validation.edge.files``), case errors become one line
naming the key (``validation.edge.errors``), progress goes to stderr through the one renderer.
Heavy modules are imported in the handlers so ``pasoro --help`` stays fast.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from validation.cli import calibrate as calibrate_cli
from validation.edge import errors, files
from validation.edge.progress import ProgressRenderer

MODE_CHOICES = ("uniaxial", "equibiaxial", "pure_shear")
#: Parameter names of the fitting library -> the flags of ``fit-material``.
_FIT_FLAGS = {"strain_max": "--strain-max", "order": "--order", "mode": "--mode"}
#: Tag values of the case file's discriminated ``[[constraint]]`` union (not part of a key).
_CASE_TAGS = ("constraint:fixed", "constraint:rotation")  # not [[rigid_body]].rotation


def case_from_dict(data: dict, base_dir: str | Path = "."):
    """Validate a case given as a dict: ``ValueError`` with one line naming the key."""
    from fea.case import parse_case

    return errors.call(parse_case, data, base_dir=base_dir, tags=_CASE_TAGS, short=True)


def load_case(path: str | Path):
    """Read and validate a case file: ``ValueError`` naming the file or the key. A ``[part]``
    table is meshed first (``validation.parts.resolve_part``, cached by input hash)."""
    data = files.read_toml("CASE", path)
    if "part" in data:
        from validation.parts import resolve_part

        data, _ = resolve_part(data, Path(path).parent)
    return case_from_dict(data, base_dir=Path(path).parent)


def _run(args: argparse.Namespace) -> dict:
    from validation.fea_run import run_case

    case = load_case(args.case)  # before any meshing or file
    if case.geometry.kind == "mesh":
        files.input_file("geometry.file", case.mesh_file)
    out = files.output_dir("--out", args.out)
    with ProgressRenderer(enabled=not args.no_progress) as progress:
        return run_case(case, out, progress, case_path=str(args.case))


def _bench(args: argparse.Namespace) -> dict:
    if args.cases is not None:
        from validation import case_benchmark

        names = args.cases or list(case_benchmark.BUDGETS)
        with ProgressRenderer(enabled=not args.no_progress) as progress:
            result = case_benchmark.run_cases(names, args.out, progress)
        result["table"] = case_benchmark.format_table(result)
        return result
    from fea.benchmark import run_benchmark
    from validation.fea_run import case_region

    with ProgressRenderer(enabled=not args.no_progress) as progress:
        return run_benchmark(case_region, quick=args.quick, progress=progress)


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add this package's sub-commands to ``group`` (each with ``parents=[common]``)."""
    p = group.add_parser(
        "run",
        parents=[common],
        help="solve a TOML case file (mm, kPa) and write VTU/PVD/JSON/PNG results",
        description=(
            "Solve a case file: geometry (thick_cylinder | thick_sphere | block | mesh), mesh "
            "size (mm), Yeoh material (MPa), cavity pressure (kPa) or block stretch, or a "
            "cavity's volume ([load.volume_control]). Prints dofs, linear solver, wall time (s) "
            "and per step the pressure per cavity (kPa), volumes, elongation, Newton "
            "iterations. Each converged step is written as it converges. Exit code 1 if the "
            "solve did not converge or reached a non-physical state (the last converged state "
            "is kept)."
        ),
    )
    p.add_argument("case", metavar="CASE.toml", help="case file (see fea/examples/*.toml)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    p.set_defaults(handler=_run)

    b = group.add_parser(
        "bench",
        parents=[common],
        help="benchmark: thick cylinder vs FElupe at equal accuracy, 3D sphere s/iteration",
        description=(
            "(a) plane-strain thick cylinder refined until the inner-stretch error <= 1e-5 "
            "against the closed form, pasoro and FElupe (optional 'bench' extra) in one run: "
            "DOFs, iterations, wall time (s), ratio; (b) 3D thick sphere octant on tetra10 at "
            "~45k DOFs: s per Newton iteration, linear-solve share, peak memory (MiB), error."
        ),
    )
    b.add_argument("--quick", action="store_true", help="small sizes (a smoke run, ~1 min)")
    b.add_argument(
        "--cases", nargs="*", metavar="NAME", default=None,
        help="instead: run shipped cases of validation/cases (default fae_axisym fae_3d "
             "robot_one_group), each in a child process: DOFs, iterations, s/iteration, "
             "linear-solve share, peak memory (GB), against issue 10's budgets")
    b.add_argument("--out", metavar="DIR", default="bench-cases",
                   help="with --cases: folder for the cases' results (default bench-cases)")
    b.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    b.set_defaults(handler=_bench)

    _register_fit(group, common)
    calibrate_cli.register(group, common, case_from_dict)


# -- fit-material ---------------------------------------------------------------------------
def _register_fit(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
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
            "residuals, the strain range used, and a Drucker stability check. Example inputs: "
            "fea/examples/data.csv, fea/examples/my_test.csv."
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
    p.add_argument(
        "--png", metavar="OUT",
        help="write a PNG of the data against the fit: a file ending in .png, or an existing "
        "folder (the picture is then OUT/fit.png)",
    )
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
    for name, flag in _FIT_FLAGS.items():
        if text.startswith(f"{name} = "):
            return ValueError(flag + text[len(name) :])
    return exc


def _resolve_file(file: str) -> Path:
    """``file`` itself if it exists, else the shipped data of the library entry so named."""
    path = Path(file)
    if path.exists():
        return files.input_file("FILE", path)
    from fea.materials.library import available_materials, normalize_name, source_data_path

    if normalize_name(file) in available_materials():
        try:
            return source_data_path(file)
        except ValueError:
            pass
    return files.input_file("FILE", path)  # "no such file", naming FILE


def png_path(value: str) -> Path:
    """Where ``--png`` writes: an existing folder gets ``fit.png``; else a .png file path."""
    path = Path(value)
    if path.is_dir():
        files.output_dir("--png", path, create=False)
        return path / "fit.png"
    return files.output_file("--png", path, suffix=".png")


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
    png = png_path(args.png) if args.png else None

    from fea.materials.fitting import fit_yeoh, plot_fit
    from fea.materials.stability import check_stability
    from fea.materials.testdata import read_test_data

    path = _resolve_file(args.file)
    files.read_text("FILE", path)  # UTF-8, named, before the reader replaces bad bytes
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
    if png is not None:
        result["png"] = str(plot_fit(fit, data, png))
    return result


__all__ = ["case_from_dict", "fit_material_command", "load_case", "png_path", "register"]
