"""FEA results for the report: the shipped cases run through ``fea``'s run API, cached.

Each case's result lives in ``<cache>/<case>-<key>/`` where ``key`` is a sha256 of the case
file, the mesh file it names (if any) and the versions of pasoro and scikit-fem: a second
report reuses every result whose inputs did not change. A result counts only when its
``report-cache.json`` marker exists, written after the run finished (converged or not: the
same inputs fail the same way), so a killed run is redone rather than half-read.

Until ``validation/cases/fae_axisym.toml`` ships, the axisymmetric FAE comes from a case
made here (:func:`builtin_fae_axisym`): geometry's default FAE (r, z) mesh, Dragon Skin 10
silicone with a steel coil, all cavities 0 -> 45 kPa, base fixed. Its top is free, so its
elongation is the area-weighted mean axial displacement of ``top`` (:func:`top_mean_uz`).
"""

from __future__ import annotations

import hashlib
import inspect
import json
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from validation.shipped_cases import CASES_DIR

#: The cases the report reads, in run order; the first is the quick one.
CASE_NAMES = ("fae_axisym", "robot_one_group", "robot_two_groups", "robot_hold_sweep",
              "robot_blocked_force", "fae_3d")
MARKER = "report-cache.json"
#: The status of a result given by ``pasoro report --fea-results``.
GIVEN = "given"

BUILTIN_FAE_AXISYM = """\
# Made by pasoro report (validation/report/fea_source.py) until validation/cases ships one.
[geometry]
kind = "mesh"
file = "fae_axisym.msh"
analysis = "axisymmetric"
[material]
name = "dragon-skin-10-medium"
[material.subdomain.coil]
name = "steel"
[load]
steps = 9
{cavities}
[[constraint]]
boundary = "base"
[[constraint]]
boundary = "axis"
components = ["r"]
[output]
png = false
"""


@dataclass
class CaseInput:
    """A case to run: its name, file, and the text its cache key is made of."""

    name: str
    path: Path
    origin: str  # "shipped" or "built-in"
    key_material: bytes = b""


@dataclass
class FeaResult:
    """One case's result. ``status``: ran, cached, given, skipped, missing or failed.

    ``given``: a ``pasoro fea run`` result of ``pasoro report --fea-results``
    (:func:`given_results`); ``provenance`` names its folder and ``case_check`` says whether
    its case text is the shipped case's (``case_match``: same, differs or unchecked).
    """

    name: str
    status: str
    reason: str = ""
    case_path: str | None = None
    case_sha256: str | None = None
    out_dir: Path | None = None
    summary: dict[str, Any] = field(default_factory=dict)
    wall_s: float = 0.0
    origin: str = ""
    provenance: str = ""
    case_match: str | None = None
    case_check: str = ""

    @property
    def available(self) -> bool:
        """Converged and read (a failed run's converged steps are used where noted); a given
        result with converged steps (a partial one's are used, and the page says so)."""
        if self.status == GIVEN:
            return bool(self.summary.get("steps"))
        return self.status in ("ran", "cached") and bool(self.summary)

    @property
    def given(self) -> bool:
        return self.status == GIVEN

    @property
    def partial(self) -> bool:
        """Converged steps, but the run did not converge (failed, stopped or killed)."""
        return bool(self.summary.get("steps")) and not self.summary.get("converged", False)

    @property
    def last_pressure_kpa(self) -> float | None:
        steps = self.summary.get("steps") or []
        return step_pressure_kpa(steps[-1]) if steps else None

    def as_dict(self) -> dict[str, Any]:
        out = {"name": self.name, "status": self.status, "reason": self.reason,
               "case": self.case_path, "case_sha256": self.case_sha256,
               "result_dir": None if self.out_dir is None else str(self.out_dir),
               "converged": self.summary.get("converged"), "dofs": self.summary.get("dofs"),
               "wall_s": self.wall_s, "origin": self.origin}
        if self.given:
            out.update({"provenance": self.provenance, "case_match": self.case_match,
                        "case_check": self.case_check, "partial": self.partial,
                        "run_status": self.summary.get("status"),
                        "steps": len(self.summary.get("steps") or [])})
        return out


def sha256_file(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def versions_key() -> str:
    """The package versions a cached result depends on."""
    from importlib import metadata

    parts = []
    for dist in ("pasoro", "scikit-fem"):
        try:
            parts.append(f"{dist}={metadata.version(dist)}")
        except metadata.PackageNotFoundError:
            parts.append(f"{dist}=?")
    return ";".join(parts)


def cache_key(case: CaseInput) -> str:
    """sha256 over the case file, the mesh file it names, extra key material and versions."""
    h = hashlib.sha256()
    data = case.path.read_bytes()
    h.update(data)
    mesh = _mesh_file(case.path)
    if mesh is not None and mesh.is_file():
        h.update(mesh.read_bytes())
    h.update(case.key_material)
    h.update(versions_key().encode())
    h.update(_geometry_key())
    return h.hexdigest()


def _geometry_key() -> bytes:
    """The default geometry: cases with a ``[part]`` table mesh it at run time."""
    try:
        from geometry.parameters import DEFAULT_GEOMETRY
    except ImportError:  # pragma: no cover - geometry ships with the project
        return b""
    return repr(DEFAULT_GEOMETRY).encode()


def _mesh_file(case_path: Path) -> Path | None:
    from validation.edge.files import read_toml

    try:
        data = read_toml("CASE", case_path)
    except ValueError:
        return None
    name = data.get("geometry", {}).get("file")
    return None if not isinstance(name, str) else (case_path.parent / name)


def shipped_case(name: str, cases_dir: Path = CASES_DIR) -> CaseInput | None:
    path = cases_dir / f"{name}.toml"
    return CaseInput(name, path, "shipped") if path.is_file() else None


def builtin_fae_axisym(work: Path, size_mm: float = 2.5, max_kpa: float = 45.0) -> CaseInput:
    """The axisymmetric FAE case made from today's geometry and fea APIs (see module doc)."""
    from geometry import mesh, solids
    from geometry.parameters import DEFAULT_GEOMETRY

    fae = DEFAULT_GEOMETRY.fae
    cavities = "\n".join(
        f'[[load.cavity]]\nboundary = "cavity_L{j}"\npressure_kpa = {max_kpa}'
        for j in range(1, fae.layers + 1))
    text = BUILTIN_FAE_AXISYM.format(cavities=cavities)
    key = f"{fae!r};size={size_mm}".encode()
    folder = work / "inputs" / "fae_axisym-builtin"
    folder.mkdir(parents=True, exist_ok=True)
    case_path = folder / "fae_axisym.toml"
    stamp = folder / "inputs.key"
    mesh_path = folder / "fae_axisym.msh"
    if not (stamp.is_file() and stamp.read_bytes() == key and mesh_path.is_file()):
        with solids.gmsh_session():
            built = mesh.build_axisymmetric_model(fae)
            mesh.apply_mesh_size(built, size_mm, 2, dim=2)
            mesh.generate(built, 2, mesh_path)
        stamp.write_bytes(key)
    case_path.write_text(text)
    # the key is the case text and the geometry, not the mesh bytes (gmsh's files carry no
    # guarantee of byte-identity between runs)
    return CaseInput("fae_axisym", case_path, "built-in", key_material=key)


def _quiet(stage: str, done: float, total: float | None = None, info: str = "") -> None:
    del stage, done, total, info


def _call_run_case(case_path: Path, out_dir: Path, progress: Callable | None) -> dict:
    """Run a case file through the fea run API: the edge's runner (``validation.fea_run``,
    a progress callback) where it exists, else ``fea.run.run_case`` (a bool: quiet)."""
    try:
        from validation.cli.fea import load_case
        from validation.fea_run import run_case as edge_run_case
    except ImportError:
        edge_run_case = None
    if edge_run_case is not None:
        case = load_case(case_path)
        extra = {"png": False} if "png" in inspect.signature(edge_run_case).parameters else {}
        return edge_run_case(case, out_dir, progress or _quiet, case_path=str(case_path),
                             **extra)
    from fea.case import load_case as fea_load_case
    from fea.run import run_case

    case = fea_load_case(case_path)
    params = inspect.signature(run_case).parameters
    kwargs: dict[str, Any] = {"case_path": str(case_path)}
    if "progress" in params:
        takes_bool = isinstance(params["progress"].default, bool)
        kwargs["progress"] = False if takes_bool or progress is None else progress
    return run_case(case, out_dir, **kwargs)


def load_cached(case: CaseInput, cache_dir: Path) -> tuple[Path, dict | None]:
    key = cache_key(case)
    folder = cache_dir / f"{case.name}-{key[:16]}"
    marker = folder / MARKER
    if marker.is_file():
        try:
            return folder, json.loads(marker.read_text())
        except (OSError, json.JSONDecodeError):
            return folder, None
    return folder, None


def run_or_load(case: CaseInput, cache_dir: Path, progress: Callable | None = None,
                run: bool = True) -> FeaResult:
    """The case's cached result, or (``run``) a fresh run stored in the cache."""
    sha = sha256_file(case.path)
    folder, cached = load_cached(case, cache_dir)
    base = FeaResult(case.name, "missing", case_path=str(case.path), case_sha256=sha,
                     out_dir=folder, origin=case.origin)
    if cached is not None:
        base.summary = cached.get("summary", {})
        base.wall_s = float(cached.get("wall_s", 0.0))
        base.status = "cached"
        if not base.summary.get("converged", False):
            base.status = "failed"
            base.reason = f"(cached) did not converge: {base.summary.get('message', '?')}"
        return base
    if not run:
        base.status, base.reason = "skipped", ("no cached result (only fae_axisym is solved "
                                               "by default; --solve-3d runs the 3D cases)")
        return base
    if folder.exists():
        shutil.rmtree(folder)  # an unfinished earlier run
    folder.mkdir(parents=True)
    start = time.perf_counter()
    try:
        summary = _call_run_case(case.path, folder, progress)
    except (ValueError, RuntimeError, OSError) as exc:
        base.status, base.reason = "failed", f"{type(exc).__name__}: {exc}"
        return base
    wall = time.perf_counter() - start
    # a finished run is cached also when it did not converge: the same inputs fail the same
    # way, and its converged steps are still worth plotting
    (folder / MARKER).write_text(json.dumps(
        {"case": str(case.path), "case_sha256": sha, "versions": versions_key(),
         "wall_s": wall, "summary": _jsonable(summary)}, default=str))
    base.summary, base.wall_s = summary, wall
    if not summary.get("converged", False):
        base.status = "failed"
        base.reason = f"did not converge: {summary.get('message', '?')}"
        return base
    base.status = "ran"
    return base


# -- results given by the user (pasoro report --fea-results) -------------------------------

#: What ``--fea-results`` expects, for its error messages.
GIVEN_EXPECTED = ("a folder holding 'pasoro fea run CASE.toml --out D' output folders "
                  "(D/summary.json) or such summary JSON files")


def given_results(dirs: Sequence[str | Path], names: Sequence[str] = CASE_NAMES,
                  cases_dir: Path = CASES_DIR, flag: str = "--fea-results"
                  ) -> dict[str, FeaResult]:
    """The ``pasoro fea run`` results under ``dirs``, by case name: each run summary found
    (:func:`validation.fea_results.run_summaries`) whose recorded ``case`` path has one of
    ``names`` as its file name stem, as a ``given`` result (:func:`given_result`). A value
    ``CASE=DIR`` names the case of DIR's one summary (a run of an edited copy of a shipped
    case file); its case check then compares with the shipped CASE.

    ``ValueError`` naming ``flag`` when a folder does not exist, holds no run summary of one
    of ``names``, holds steps that are not objects, or when two results name the same case.
    Summaries of other cases are passed over.
    """
    from validation import fea_results

    found: dict[str, FeaResult] = {}
    for value in dirs:
        forced, _, path = str(value).partition("=") if "=" in str(value) else ("", "", value)
        root = Path(path)
        head = f"{flag} = {str(value)!r} is not allowed"
        if forced and forced not in names:
            raise ValueError(f"{head}: {forced!r} is not one of the report's cases "
                             f"({', '.join(names)}); give CASE=DIR or DIR")
        if not root.exists():
            raise ValueError(f"{head}: no such directory; expected {GIVEN_EXPECTED}")
        if not root.is_dir():
            raise ValueError(f"{head}: not a directory; expected {GIVEN_EXPECTED} (give the "
                             "folder that holds the summary)")
        summaries = fea_results.run_summaries(root)
        matched = [s for s in summaries if s.case_name in names]
        if forced:
            if len(summaries) != 1:
                raise ValueError(f"{head}: {len(summaries)} run summaries in it; CASE=DIR "
                                 f"takes a folder with exactly one ({GIVEN_EXPECTED})")
            matched = summaries
        if not matched:
            other = sorted({s.case_name or "(no case recorded)" for s in summaries})
            seen = (f"only run summaries of other cases ({', '.join(other)})" if other
                    else "no run summary (a JSON object with a 'steps' list)")
            raise ValueError(f"{head}: {seen} in it; expected {GIVEN_EXPECTED}, of one of "
                             f"the report's cases ({', '.join(names)})")
        for s in matched:
            steps = s.data.get("steps")
            if not isinstance(steps, list) or not all(isinstance(t, dict) for t in steps):
                raise ValueError(f"{head}: {s.path}: 'steps' is not a list of step objects; "
                                 f"expected {GIVEN_EXPECTED}")
            name = forced or str(s.case_name)
            if name in found:
                raise ValueError(f"{head}: two results of {name}: {found[name].provenance} "
                                 f"and {s.folder}; give only the folder of the one to use")
            found[name] = given_result(s, cases_dir, name)
    return found


def given_result(found: Any, cases_dir: Path = CASES_DIR, name: str | None = None
                 ) -> FeaResult:
    """A found run summary (:class:`validation.fea_results.FoundJson`) as a ``given`` result
    of case ``name`` (default: its recorded case's stem): its folder is the provenance, its
    converged steps the data (a stopped or failed run's too, stated in ``reason``), and its
    case checked against the shipped one (:func:`case_check`)."""
    data = found.data
    name = name or str(found.case_name)
    steps = data.get("steps") or []
    match, check, sha = case_check(data, cases_dir / f"{name}.toml", found.folder)
    run_status = data.get("status") or ("converged" if data.get("converged") else "?")
    reasons = []
    if not steps:
        reasons.append(f"the given result has no converged step (run status {run_status!r})")
    elif not data.get("converged", False):
        last = step_pressure_kpa(steps[-1])
        reasons.append(f"partial: run status {run_status!r} "
                       f"({data.get('message', 'no message')}); its {len(steps)} converged "
                       f"steps, to {last:.3g} kPa, are used")
    reasons.append(check)
    try:
        wall = float(data.get("wall_s") or 0.0)
    except (TypeError, ValueError):
        wall = 0.0
    return FeaResult(name, GIVEN, "; ".join(reasons), case_path=str(data.get("case")),
                     case_sha256=sha, out_dir=found.folder, summary=data, wall_s=wall,
                     origin="given (--fea-results)", provenance=str(found.folder),
                     case_match=match, case_check=check)


def case_check(data: dict, shipped: Path, folder: Path | None = None
               ) -> tuple[str, str, str | None]:
    """(match, sentence, recorded sha256) of a summary's case against the shipped case file.

    match ``same`` or ``differs``: the summary records the case's sha256 (``case_sha256``,
    which ``pasoro fea run`` writes) or text (``case_text``). Older summaries record only the
    ``case`` path: when that path is found (absolute, or relative to the working folder,
    the result folder's parent or the repository) and is another file than the shipped one
    whose text differs from it today, ``differs``; else ``unchecked`` (taken as given).
    """
    recorded = data.get("case_sha256")
    recorded = recorded.lower() if isinstance(recorded, str) and recorded else None
    if recorded is None and isinstance(data.get("case_text"), str):
        recorded = hashlib.sha256(data["case_text"].encode()).hexdigest()
    if not shipped.is_file():
        return ("unchecked", f"taken as given: no shipped {shipped.name} to compare its case "
                "with", recorded)
    want = sha256_file(shipped)
    if recorded is not None:
        if recorded == want:
            return ("same", f"its recorded case text is the shipped {shipped.name}'s "
                    f"(sha256 {want[:12]})", recorded)
        return ("differs", f"CASE DIFFERS: its recorded case text (sha256 {recorded[:12]}) "
                f"is not the shipped {shipped.name} ({want[:12]}): this is not the shipped "
                "case's result", recorded)
    note = ""
    path = _recorded_case_file(data.get("case"), folder)
    if path is not None and not path.samefile(shipped):
        if sha256_file(path) != want:
            return ("differs", f"CASE DIFFERS: its recorded case file {path} is not the "
                    f"shipped {shipped.name} and its text differs from it: this is not the "
                    "shipped case's result", None)
        note = f"; its recorded case file {path} has the shipped text today"
    return ("unchecked", "taken as given: the summary records no case hash or text, so "
            f"its case is not checked against the shipped {shipped.name}" + note, None)


def _recorded_case_file(case: Any, folder: Path | None) -> Path | None:
    if not isinstance(case, str) or not case.strip():
        return None
    path = Path(case)
    if path.is_absolute():
        return path if path.is_file() else None
    bases = [Path.cwd(), *([folder.parent] if folder is not None else []),
             CASES_DIR.parents[1]]
    return next((b / path for b in bases if (b / path).is_file()), None)


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value, default=lambda v: v.tolist()
                                 if hasattr(v, "tolist") else str(v)))


# -- extraction ----------------------------------------------------------------------------


def step_pressure_kpa(step: dict, prefix: str = "cavity") -> float:
    """The largest cavity pressure of a step (kPa); ``pressure_kpa`` is a float or a table."""
    p = step.get("pressure_kpa")
    if isinstance(p, dict):
        values = [float(v) for k, v in p.items() if str(k).startswith(prefix)]
        return max(values) if values else float("nan")
    return float(p) if p is not None else float("nan")


def top_mean_uz(vtu_path: Path) -> float:
    """Area-weighted mean axial displacement (mm) of the flat top of an (r, z) VTU.

    The top is the set of points at the largest z of the undeformed section; the weight is
    the ring's area ``2 pi r dr`` (trapezoidal over the nodes, mid-edge nodes included).
    """
    import meshio

    m = meshio.read(str(vtu_path))
    x, u = m.points, m.point_data["displacement_mm"]
    top = np.abs(x[:, 1] - x[:, 1].max()) < 1e-9
    order = np.argsort(x[top, 0])
    r, uz = x[top, 0][order], u[top, 1][order]
    return float(np.trapezoid(uz * r, r) / np.trapezoid(r, r))


def fae_elongation(result: FeaResult) -> tuple[np.ndarray, np.ndarray, str]:
    """(pressure kPa, dL mm, how dL was measured) of an FAE result, starting at (0, 0)."""
    steps = result.summary.get("steps", [])
    if not steps:
        raise ValueError("the result has no converged steps")
    if all("elongation_mm" in s for s in steps):
        p = [step_pressure_kpa(s) for s in steps]
        dl = [float(s["elongation_mm"]) for s in steps]
        how = _elongation_how(str(steps[-1].get("elongation_source", "")))
    else:
        if result.out_dir is None:
            raise ValueError("no result folder to read the VTU files from")
        vtus = sorted(result.out_dir.glob("step_*.vtu"))
        if len(vtus) != len(steps):
            raise ValueError(f"{len(vtus)} VTU files for {len(steps)} steps")
        if result.summary.get("analysis") != "axisymmetric":
            raise ValueError("no elongation_mm in the output and not an (r, z) model")
        p = [step_pressure_kpa(s) for s in steps]
        dl = [top_mean_uz(v) for v in vtus]
        how = "area-weighted mean axial displacement of the free top (no rigid top)"
    return np.r_[0.0, p], np.r_[0.0, dl], how


def _elongation_how(source: str) -> str:
    """A reader's phrase for the case output's ``elongation_source``."""
    if source == "top_mean":
        return "area-weighted mean axial displacement of the top (no rigid top)"
    if source.startswith("rigid_body:"):
        return f"axial translation of the rigid top '{source.split(':', 1)[1]}'"
    return f"elongation_mm of the case output ({source or 'source not stated'})"


def rigid_body_entry(step: dict, name: str = "platform_moving") -> dict | None:
    """Rigid body ``name``'s entry (pose, reaction) in one step of a summary, or None."""
    for key in ("rigid_bodies", "rigid", "bodies"):
        bodies = step.get(key)
        if isinstance(bodies, dict) and isinstance(bodies.get(name), dict):
            return bodies[name]
        if isinstance(bodies, list):
            for b in bodies:
                if isinstance(b, dict) and b.get("name") == name:
                    return b
    return None


def group_pressures_kpa(step: dict) -> np.ndarray:
    """Group 1-3 pressures (kPa) of a robot step: the largest of ``cavity_E{i}_*``."""
    p = step.get("pressure_kpa")
    out = np.zeros(3)
    if isinstance(p, dict):
        for k, v in p.items():
            for g in (1, 2, 3):
                if str(k).startswith(f"cavity_E{g}"):
                    out[g - 1] = max(out[g - 1], float(v))
    return out


def robot_attitudes(result: FeaResult) -> dict[str, np.ndarray]:
    """Per step: group pressures (kPa), platform alpha and theta (deg) of ``platform_moving``."""
    rows = []
    for s in result.summary.get("steps", []):
        body = rigid_body_entry(s)
        if body is None:
            raise ValueError("the steps carry no pose of rigid body 'platform_moving'")
        alpha = body.get("alpha_deg")
        theta = body.get("theta_deg")
        if alpha is None:
            raise ValueError("the platform_moving pose has no alpha_deg")
        rows.append([*group_pressures_kpa(s), float(alpha),
                     float("nan") if theta is None else float(theta)])
    if not rows:
        raise ValueError("the result has no converged steps")
    a = np.array(rows)
    return {"pressures_kpa": a[:, :3], "alpha_deg": a[:, 3], "theta_deg": a[:, 4]}


def robot_reactions(result: FeaResult) -> dict[str, np.ndarray]:
    """Per step: group pressures (kPa), the platform's normal reaction force F1 (N), its
    alpha (deg) and whether a stage held it (``held``)."""
    rows = []
    for s in result.summary.get("steps", []):
        body = rigid_body_entry(s)
        if body is None:
            raise ValueError("the steps carry no reaction of rigid body 'platform_moving'")
        force = body.get("reaction_force_n", body.get("force_n"))
        if force is None:
            raise ValueError("the platform_moving entry has no reaction_force_n")
        f = np.atleast_1d(np.asarray(force, dtype=float))
        rot = body.get("rotation_matrix")
        # F1 of eq. (21): the component along the platform's normal (its rotated z axis)
        normal = np.asarray(rot, dtype=float)[:, 2] if rot is not None and f.size == 3 else None
        f1 = abs(float(f @ normal)) if normal is not None else float(np.linalg.norm(f))
        rows.append([*group_pressures_kpa(s), f1,
                     float(body.get("alpha_deg", float("nan"))), bool(body.get("held"))])
    if not rows:
        raise ValueError("the result has no converged steps")
    a = np.array(rows, dtype=float)
    return {"pressures_kpa": a[:, :3], "force_n": a[:, 3], "alpha_deg": a[:, 4],
            "held": a[:, 5] > 0.5}


def hold_sweep_points(result: FeaResult, hold_kpa: tuple[float, ...], held: int = 1,
                      swept: int = 2, tol_kpa: float = 0.05) -> dict[float, tuple]:
    """Held pressure -> (swept pressure kPa, alpha deg) of the steps where group ``held``
    sits at that pressure (the ramps up to it are left out)."""
    a = robot_attitudes(result)
    out: dict[float, tuple] = {}
    for h in hold_kpa:
        on = np.abs(a["pressures_kpa"][:, held - 1] - h) <= tol_kpa
        if on.any():
            out[h] = (a["pressures_kpa"][on, swept - 1], a["alpha_deg"][on])
    return out


def blocked_force_points(result: FeaResult, alphas_deg: tuple[float, ...],
                         tol_deg: float = 1.0, tol_kpa: float = 1e-6) -> dict[tuple, tuple]:
    """(fixture alpha, swept group, held groups) -> (increment kPa, F1 N) of a blocked-force
    result: stages that hold ``platform_moving`` (``hold``) and raise one group after the
    other (the shipped case's order).

    A hold's base is the free step before it (the robot bent by group 1, Sec. V-C); its alpha
    is the fixture's. The increments are the pressures above the base's and the force is F1
    less the base's. A step belongs to group g's sweep when the groups before g are at the top
    increment and the ones after it at zero; the way back (falling increments) is in none.
    """
    r = robot_reactions(result)
    held = r["held"]
    out: dict[tuple, tuple] = {}
    starts = [k for k in range(1, held.size) if held[k] and not held[k - 1]]
    for first in starts:
        base = first - 1
        fixture = alphas_deg[int(np.argmin(np.abs(np.asarray(alphas_deg)
                                                  - r["alpha_deg"][base])))]
        if abs(fixture - r["alpha_deg"][base]) > tol_deg:
            continue
        end = first
        while end < held.size and held[end]:
            end += 1
        inc = r["pressures_kpa"][first:end] - r["pressures_kpa"][base]
        total = inc.sum(axis=1)
        falls = np.flatnonzero(np.diff(total) < -tol_kpa)
        inc = inc[: falls[0] + 1] if falls.size else inc
        force = r["force_n"][first : first + len(inc)] - r["force_n"][base]
        top = float(inc.max())
        for k in range(len(inc)):
            for g in (1, 2, 3):
                before, after = inc[k, : g - 1], inc[k, g:]
                if np.all(np.abs(before - top) <= tol_kpa) and np.all(after <= tol_kpa):
                    key = (fixture, g, tuple(range(1, g)))
                    x, y = out.get(key, (np.zeros(0), np.zeros(0)))
                    # no break: the end of one group's sweep starts the next group's
                    out[key] = (np.r_[x, inc[k, g - 1]], np.r_[y, force[k]])
    return out
