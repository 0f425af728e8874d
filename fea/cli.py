"""``pasoro fea ...``: the command group owned by ``fea``.

- ``pasoro fea run CASE.toml --out DIR [--json]``: solve a case file (see ``fea.case``).
- ``pasoro fea bench [--quick] [--json]``: the pasoro-vs-FElupe benchmark (``fea.benchmark``).
- ``pasoro fea fit-material ...``: Yeoh fitting (``fea.cli_fit``).

Handlers import heavy modules lazily so ``pasoro --help`` stays fast.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from fea.cli_fit import register_fit


def _run(args: argparse.Namespace) -> dict:
    from fea.case import load_case
    from fea.run import run_case

    case = load_case(args.case)  # ValueError naming the key, before any meshing
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out = {str(out)!r} is not allowed: exists and is not a directory")
    return run_case(case, out, progress=not args.no_progress, case_path=str(args.case))


def _bench(args: argparse.Namespace) -> dict:
    from fea.benchmark import run_benchmark

    return run_benchmark(quick=args.quick, progress=not args.no_progress)


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add this package's sub-commands to ``group`` (each with ``parents=[common]``)."""
    p = group.add_parser(
        "run",
        parents=[common],
        help="solve a TOML case file (mm, kPa) and write VTU/PVD/JSON/PNG results",
        description=(
            "Solve a case file: geometry (thick_cylinder | thick_sphere | block | mesh), mesh "
            "size (mm), Yeoh material (MPa), cavity pressure (kPa) or block stretch. Prints "
            "dofs, linear solver, wall time (s) and per step the pressure (kPa), the mean inner "
            "radius (mm, from the cavity volume) and Newton iterations. Exit code 1 if the "
            "solve did not converge (the last converged state is still written)."
        ),
    )
    p.add_argument("case", metavar="CASE.toml", help="case file (see fea/examples/*.toml)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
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
    b.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    b.set_defaults(handler=_bench)

    register_fit(group, common)
