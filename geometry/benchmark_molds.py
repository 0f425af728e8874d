"""Molds benchmark: the full robot mold set, timed, against a gmsh/OCC peer of the same step.

Part of ``pasoro geometry bench``. Measures, in one run:

* ``molds``: the robot's mold set (one FAE set, three casts: outer mold halves + base, three
  wax cores, three two-half core molds) built, checked (watertight, volumes, walls,
  overhangs) and written as binary STL into a temporary directory; the budget is 30 s;
* the peer: the outer mold's core boolean (block minus the revolved FAE envelope, split into
  two halves) in gmsh's OpenCASCADE kernel against the same step in manifold3d.

Units: seconds, mm^3.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

from geometry.progress import Progress, heartbeat, quiet

#: Issue 3's budget for the full robot mold set (s, 2 cores).
MOLDS_BUDGET_S = 30.0


def _occ_block_minus_envelope(polygon, hx: float, hy: float, z_lo: float, z_hi: float) -> dict:
    """The outer mold's main boolean in gmsh OCC: block minus revolved envelope, two halves."""
    from geometry.solids import gmsh_session

    with gmsh_session() as gmsh:
        occ = gmsh.model.occ
        start = time.perf_counter()
        pts = [occ.addPoint(r, 0.0, z) for r, z in polygon]
        lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
        face = occ.addPlaneSurface([occ.addCurveLoop(lines)])
        rev = occ.revolve([(2, face)], 0, 0, 0, 0, 0, 1, 2 * math.pi)
        envelope = [(d, t) for d, t in rev if d == 3]
        block = occ.addBox(-hx, -hy, z_lo, 2 * hx, 2 * hy, z_hi - z_lo)
        mold, _ = occ.cut([(3, block)], envelope)
        half_a = occ.addBox(-hx - 1, 0.0, z_lo - 1, 2 * hx + 2, hy + 1, z_hi - z_lo + 2)
        half_b = occ.addBox(-hx - 1, -hy - 1, z_lo - 1, 2 * hx + 2, hy + 1, z_hi - z_lo + 2)
        a, _ = occ.intersect(mold, [(3, half_a)], removeObject=False)
        b, _ = occ.intersect(mold, [(3, half_b)])
        occ.synchronize()
        seconds = time.perf_counter() - start
        volume = sum(occ.getMass(d, t) for d, t in a + b)
    return {"seconds": seconds, "volume_mm3": volume}


def _manifold_block_minus_envelope(polygon, hx, hy, z_lo, z_hi, segments: int) -> dict:
    from geometry.mold.solids import box, revolve_polygons

    start = time.perf_counter()
    mold = box((-hx, -hy, z_lo), (hx, hy, z_hi)) - revolve_polygons([polygon], segments)
    a = mold ^ box((-hx - 1, 0.0, z_lo - 1), (hx + 1, hy + 1, z_hi + 1))
    b = mold ^ box((-hx - 1, -hy - 1, z_lo - 1), (hx + 1, 0.0, z_hi + 1))
    volume = a.volume() + b.volume()  # forces the lazy booleans
    return {"seconds": time.perf_counter() - start, "volume_mm3": volume}


def molds(repeats: int = 3, progress: Progress | None = None) -> dict:
    """Time the robot's full mold set and the outer-mold boolean against gmsh/OCC."""
    from geometry import profile
    from geometry.mold import build_for, export_mold_set
    from geometry.mold.build import block_dims
    from geometry.mold.settings import MoldSettings
    from geometry.parameters import DEFAULT_GEOMETRY

    settings = MoldSettings()
    times, build_times = [], []
    report: dict = {}
    say = progress or quiet
    for k in range(repeats):
        start = time.perf_counter()
        with heartbeat(say, "bench molds", k, repeats, f"robot mold set {k + 1}/{repeats}"):
            mold_set = build_for(DEFAULT_GEOMETRY, "robot", settings)
            build_times.append(time.perf_counter() - start)
            with tempfile.TemporaryDirectory() as tmp:
                parts = export_mold_set(mold_set, Path(tmp), settings, prefix="robot_")
        times.append(time.perf_counter() - start)
        report = {
            "unique_parts": len(parts),
            "parts_to_make": sum(p["quantity"] for p in parts),
            "printed_parts": sum(p["quantity"] for p in parts if p["kind"] == "printed"),
            "wax_cores": sum(p["quantity"] for p in parts if p["kind"] == "wax"),
            "triangles": sum(p["triangles"] for p in parts),
            "all_watertight": all(p["watertight"] for p in parts),
            "volume_check": mold_set.volume.as_dict(),
        }
    fae = DEFAULT_GEOMETRY.fae
    polygon = profile.envelope_outline(fae.fau, fae.layers)
    hx, hy, z_lo, z_hi = block_dims(fae.fau.outer_radius_mm, 0.0, fae.height_mm, settings)
    ours = min(
        (
            _manifold_block_minus_envelope(polygon, hx, hy, z_lo, z_hi, settings.segments)
            for _ in range(repeats)
        ),
        key=lambda r: r["seconds"],
    )
    with heartbeat(say, "bench molds", repeats, repeats + 1, "gmsh OCC peer"):
        peer = _occ_block_minus_envelope(polygon, hx, hy, z_lo, z_hi)
    say("bench molds", repeats + 1, repeats + 1, "done")
    return {
        "problem": "robot mold set: 3 x FAE (3 layers), default geometry",
        "repeats": repeats,
        "seconds_min": min(times),
        "seconds_build_min": min(build_times),
        "budget_s": MOLDS_BUDGET_S,
        "within_budget": min(times) <= MOLDS_BUDGET_S,
        **report,
        "peer": {
            "step": "block minus revolved FAE envelope, split in two halves",
            "manifold3d_s": ours["seconds"],
            "gmsh_occ_s": peer["seconds"],
            "occ_over_manifold": peer["seconds"] / ours["seconds"],
            "manifold3d_volume_mm3": ours["volume_mm3"],
            "gmsh_occ_volume_mm3": peer["volume_mm3"],
        },
    }
