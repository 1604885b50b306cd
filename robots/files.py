"""Robot model files as labs have them, read into an `MjSpec`: MJCF (a MuJoCo Menagerie folder as
it ships), URDF (MuJoCo's own URDF compiler) and dm_control's packaged models (`dm_control:NAME`,
from the installed package, offline).

Asset files (meshes, textures, height fields, skins) are looked for where MuJoCo's compiler
looks (the model's folder, its `meshdir` / `texturedir`); a URDF's `package://PKG/...` names are
found in the ancestor folder named PKG (a ROS description package), else beside the URDF. A
missing file is a `RobotError` naming the file and the folder searched, before MuJoCo's
compiler fails on it; `meshes="skip"` leaves every asset file out, with the geoms that need
them, for kinematics (the bodies whose masses those geoms gave are reported: their inverse
dynamics is refused, `Robot.dynamics_problem`).

A URDF keeps its fixed links as bodies (MuJoCo would fuse them into their parents): `tool0` or
`flange` can then be the end point.
"""
from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco

from .errors import RobotError

MESHES = ("load", "skip")          # what a model's asset files are: read, or left out
FORMATS = {".xml": "MJCF", ".urdf": "URDF"}
DM_CONTROL = "dm_control:"

# the mass bounds a model without some of its masses compiles with (its kinematics only)
BOUND_MASS, BOUND_INERTIA = 1e-6, 1e-12


@dataclass(frozen=True)
class DmControlArm:
    ee: str            # the end point: a site or body of the model
    n_dof: int
    description: str


# The files of dm_control/suite/ that are serial hinge chains from the world (tests/
# test_real_arms.py checks each, and that no other file of the package is one). Not arms:
# cartpole (a slide under its hinge), pendulum (its one body is named only at the hinge: no
# point the hinge moves), ball_in_cup, point_mass (slides only), swimmer, cheetah, hopper, walker
# (slides at the root), fish, humanoid, humanoid_CMU, quadruped, dog (free-floating), lqr (a
# template without bodies).
DM_CONTROL_ARMS = {
    "acrobot": DmControlArm("tip", 2, "dm_control acrobot: two hinges (shoulder, elbow) to its "
                                      "site 'tip'; unlimited joints"),
    "finger": DmControlArm("touchtop", 2, "dm_control finger: two hinges (proximal, distal) to "
                                          "its fingertip's site 'touchtop'; the spinner held"),
    "manipulator": DmControlArm("grasp", 4, "dm_control manipulator: a planar arm of four hinges "
                                            "to the hand's site 'grasp'; fingers, ball and peg "
                                            "held"),
    "reacher": DmControlArm("finger", 2, "dm_control reacher: two hinges (shoulder, wrist) to "
                                         "its body 'finger'"),
    "stacker": DmControlArm("grasp", 4, "dm_control stacker: the manipulator's arm, four hinges "
                                        "to the site 'grasp'; fingers and boxes held"),
}


def dm_control_file(key: str) -> Path:
    """The MJCF file of `dm_control:NAME` in the installed dm_control package (not imported)."""
    name = key.removeprefix(DM_CONTROL)
    if name not in DM_CONTROL_ARMS:
        raise RobotError(f"unknown dm_control model {key!r}: the arms among dm_control's "
                         f"packaged models are {', '.join(DM_CONTROL + n for n in DM_CONTROL_ARMS)}"
                         " (the others are not serial hinge chains from the world)")
    found = importlib.util.find_spec("dm_control")
    if found is None or not found.submodule_search_locations:
        raise RobotError(f"robot {key!r} is a model of the dm_control package, which is not "
                         "installed: pip install dm_control")
    path = Path(next(iter(found.submodule_search_locations))) / "suite" / f"{name}.xml"
    if not path.is_file():
        raise RobotError(f"robot {key!r}: the installed dm_control has no {path}")
    return path


@dataclass
class Read:
    """A model file read: its spec, the asset files left out (meshes="skip") and the bodies
    whose masses the left-out geoms gave."""

    spec: mujoco.MjSpec
    format: str
    skipped: list[str] = field(default_factory=list)
    massless: list[str] = field(default_factory=list)


def read(path: Path, name: str, meshes: str = "load") -> Read:
    """The spec of the MJCF or URDF file `path` (robot `name` in messages), its asset files
    found (`meshes="load"`, a missing one a RobotError) or left out (`meshes="skip"`)."""
    if meshes not in MESHES:
        raise RobotError(f"meshes must be one of {', '.join(MESHES)}, got {meshes!r}")
    path = Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise RobotError(f"robot file {str(path)!r}: not a model file (.xml MJCF, .urdf URDF)")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # MuJoCo's parser message names the line or the included file
        raise RobotError(f"robot {name!r}: cannot read {fmt} {path}: {exc}") from None
    if fmt == "URDF":
        spec.compiler.fusestatic = False
    out = Read(spec, fmt)
    if meshes == "skip":
        out.skipped, out.massless = _leave_out(spec)
        return out
    missing = _find(spec, path, fmt)
    if missing:
        raise RobotError(_missing_message(name, path, missing))
    return out


# -- finding asset files ------------------------------------------------------------------------

def _assets(spec):
    """(kind, element, attribute, index or None, file as written) of every file the model
    reads."""
    for kind, elements, attr in (("mesh", spec.meshes, "file"), ("height field", spec.hfields,
                                 "file"), ("skin", spec.skins, "file"),
                                 ("texture", spec.textures, "file")):
        for el in elements:
            if getattr(el, attr):
                yield kind, el, attr, None, getattr(el, attr)
    for tex in spec.textures:
        for i, f in enumerate(tex.cubefiles):
            if f:
                yield "texture", tex, "cubefiles", i, f


def _base(spec, path: Path) -> Path:
    return Path(spec.modelfiledir) if spec.modelfiledir else path.parent


def _candidates(spec, path: Path, fmt: str, kind: str, file: str) -> list[Path]:
    """Where MuJoCo's compiler looks for `file` (and, for a URDF, where a ROS package puts it)."""
    base = _base(spec, path)
    sub = spec.texturedir if kind == "texture" else spec.meshdir
    if fmt == "MJCF":
        return [base / (sub or "") / (Path(file).name if spec.strippath else file)]
    name = Path(file).name
    if file.startswith("file://"):
        return [Path(file.removeprefix("file://"))]
    if file.startswith("package://"):
        package, _, rest = file.removeprefix("package://").partition("/")
        here = base.resolve()
        found = [anc / rest for anc in (here, *here.parents) if anc.name == package]
        return [*found, base / rest, base / (sub or "") / name]
    return list(dict.fromkeys([base / (sub or "") / file, base / file, base / (sub or "") / name]))


def _find(spec, path: Path, fmt: str) -> list[tuple[str, str, str, list[Path]]]:
    """The asset files that are missing, as (kind, element name, file, folders searched); a
    URDF's files found are set to their absolute paths (MuJoCo's compiler would not resolve
    package:// names)."""
    missing = []
    for kind, el, attr, index, file in _assets(spec):
        places = _candidates(spec, path, fmt, kind, file)
        hit = next((p for p in places if p.is_file()), None)
        if hit is None:
            missing.append((kind, el.name, file, list(dict.fromkeys(p.parent for p in places))))
        elif fmt == "URDF":
            if index is None:
                setattr(el, attr, str(hit.resolve()))
            else:
                files = list(el.cubefiles)
                files[index] = str(hit.resolve())
                el.cubefiles = files
    return missing


def _missing_message(name: str, path: Path, missing) -> str:
    by_folder: dict = {}
    for kind, _, file, folders in missing:
        by_folder.setdefault((kind, tuple(folders)), []).append(file)
    parts = []
    for (kind, folders), files in by_folder.items():
        shown = ", ".join(repr(f) for f in files[:3])
        more = f" and {len(files) - 3} more" if len(files) > 3 else ""
        where = " or ".join(str(f) for f in folders)
        parts.append(f"{kind} file{'s' if len(files) > 1 else ''} {shown}{more} not found in "
                     f"{where}")
    return (f"robot {name!r} ({path}): " + "; ".join(parts) + ". Put the model's asset files "
            "where it names them (a MuJoCo Menagerie folder as it ships: the model file with its "
            "assets/ folder beside it), or leave the meshes out with meshes=skip (--set "
            "meshes=skip; kinematics only)")


# -- leaving asset files out --------------------------------------------------------------------

def _gives_mass(spec, geom, body) -> bool:
    how = spec.compiler.inertiafromgeom
    if how == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE:
        return False
    if how == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_AUTO and body.explicitinertial:
        return False
    lo, hi = spec.compiler.inertiagrouprange
    if not lo <= geom.group <= hi:
        return False
    return geom.mass > 0 if not math.isnan(geom.mass) else geom.density > 0


def _leave_out(spec) -> tuple[list[str], list[str]]:
    """Delete the geoms that need a mesh or height field, and every asset read from a file;
    returns (the files left out, the bodies whose masses those geoms gave)."""
    files = [f for *_, f in _assets(spec)]
    massless = {}
    for geom in list(spec.geoms):
        if geom.meshname or geom.hfieldname or geom.type in (mujoco.mjtGeom.mjGEOM_MESH,
                                                             mujoco.mjtGeom.mjGEOM_HFIELD):
            body = geom.parent
            if _gives_mass(spec, geom, body):
                massless[body.name] = None
            spec.delete(geom)
    for elements in (spec.meshes, spec.hfields, spec.skins):
        for el in list(elements):
            spec.delete(el)
    gone = {t.name for t in spec.textures if t.file or any(t.cubefiles)}
    for mat in spec.materials:
        if any(t in gone for t in mat.textures):
            mat.textures = ["" if t in gone else t for t in mat.textures]
    for tex in list(spec.textures):
        if tex.file or any(tex.cubefiles):
            spec.delete(tex)
    if massless:   # the model still compiles, for its kinematics
        spec.compiler.boundmass = max(spec.compiler.boundmass, BOUND_MASS)
        spec.compiler.boundinertia = max(spec.compiler.boundinertia, BOUND_INERTIA)
    return files, list(massless)
