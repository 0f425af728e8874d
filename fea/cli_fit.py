"""``pasoro fea fit-material``: fit Yeoh coefficients to stress-strain data (stub, in progress)."""

from __future__ import annotations

import argparse


def register_fit(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add the ``fit-material`` sub-command to the ``fea`` group."""
    p = group.add_parser(
        "fit-material",
        parents=[common],
        help="fit Yeoh C10, C20 (C30) to a stress-strain CSV by linear least squares (MPa)",
        description="Fit Yeoh C10, C20 (optionally C30) to nominal stress data.",
    )
    p.add_argument("file", metavar="FILE", help="CSV file (Soft Robotics Materials Database or Treloar)")
    p.add_argument("--strain-max", type=float, required=True, help="upper engineering strain (-)")

    def _handler(args: argparse.Namespace) -> dict:
        raise RuntimeError("fit-material is not implemented yet")

    p.set_defaults(handler=_handler)
