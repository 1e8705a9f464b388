"""The design: frozen, validated dataclasses read from and written to TOML templates.

A template has one table per section below. ``dimensions``, ``routing``, ``springs`` and
``mandrels`` are required (every field in them); ``model``, ``fabrication``, ``actuator`` and
``bounds`` are optional and fall back to documented defaults. Conventions (frames, signs, pose
sets) are those of ``docs/model.md``: mm, N, N·mm and rad inside the code, degrees only where a
name says ``_deg``.

Every problem is reported as a :class:`~cadgen.errors.DesignError` naming the file, the field,
the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from . import atomic
from .errors import DesignError
from .limits import ROUND_MM, check_limits, check_link_sizes, check_routing_clearance
from .resources import resolve_template

Vec2 = tuple[float, float]
#: Contact poses (theta1, theta2) deg, each optionally with its distal contact's lever ratio m1 / m2.
PoseList = tuple[tuple[float, ...], ...]

# --------------------------------------------------------------------------------------------
# Field helpers: each field carries its unit, its check and a one-line doc in its metadata.


def _positive(v: float) -> str | None:
    return None if v > 0 else "must be > 0"


def _non_negative(v: float) -> str | None:
    return None if v >= 0 else "must be >= 0"


def _between(lo: float, hi: float) -> Callable[[float], str | None]:
    def check(v: float) -> str | None:
        return None if lo <= v <= hi else f"must be between {lo:g} and {hi:g}"

    return check


def _range_pair(lo: float, hi: float) -> Callable[[Vec2], str | None]:
    def check(v: Vec2) -> str | None:
        if not (lo <= v[0] < v[1] <= hi):
            return f"must be [low, high] with {lo:g} <= low < high <= {hi:g}"
        return None

    return check


def _contact_poses(v: PoseList) -> str | None:
    for t1, t2, *_ in v:
        if not (0.0 < t1 < 180.0 and 90.0 - t1 <= t2 <= 180.0):
            return "each pose must be [theta1, theta2] deg with 0 < theta1 < 180 and 90 - theta1 <= theta2 <= 180"
    return None


def _one_of(*options: str) -> Callable[[str], str | None]:
    def check(v: str) -> str | None:
        return None if v in options else "must be one of " + ", ".join(repr(o) for o in options)

    return check


def spec(default: Any = dataclasses.MISSING, *, check=None, doc: str = "") -> Any:
    """A dataclass field with a validation callback and a doc line in its metadata."""
    meta = {"check": check, "doc": doc}
    if default is dataclasses.MISSING:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


# --------------------------------------------------------------------------------------------
# Sections


@dataclass(frozen=True)
class Dimensions:
    """Link lengths and thicknesses (paper Sec. IV, Table I). Joint axes lie on centre lines."""

    palm_length_mm: float = spec(check=_positive, doc="distance between the two proximal joint axes")
    palm_thickness_mm: float = spec(check=_positive, doc="palm bar thickness")
    proximal_length_mm: float = spec(check=_positive, doc="proximal joint to distal joint")
    proximal_thickness_mm: float = spec(check=_positive, doc="proximal link thickness")
    distal_length_mm: float = spec(check=_positive, doc="distal joint to fingertip")
    distal_thickness_mm: float = spec(check=_positive, doc="distal link thickness")


@dataclass(frozen=True)
class Routing:
    """Flexor routing points (x, y) in mm, each in its link frame (x distal, y to the inner side).

    t0 is in the palm frame located at the proximal joint (x pointing away from the palm centre);
    t1, t2 in the proximal frame located at the distal joint; t3, the anchor, in the distal frame
    located at the fingertip. So every x is <= 0 and at most the link's length in magnitude.
    """

    t0_mm: Vec2 = spec(doc="palm routing point, palm frame at the proximal joint")
    t1_mm: Vec2 = spec(doc="first proximal routing point, proximal frame at the distal joint")
    t2_mm: Vec2 = spec(doc="second proximal routing point, proximal frame at the distal joint")
    t3_mm: Vec2 = spec(doc="flexor anchor, distal frame at the fingertip")


@dataclass(frozen=True)
class Springs:
    """Joint torsion springs and the extensor's linear spring (Table II)."""

    k1_nmm_per_rad: float = spec(check=_positive, doc="proximal joint spring rate")
    pretension1_rad: float = spec(check=_non_negative, doc="proximal spring deflection at the open pose")
    k2_nmm_per_rad: float = spec(check=_positive, doc="distal joint spring rate")
    pretension2_rad: float = spec(check=_non_negative, doc="distal spring deflection at the open pose")
    extensor_rate_n_per_mm: float = spec(check=_non_negative, doc="extensor linear spring rate")
    extensor_pretension_mm: float = spec(check=_non_negative, doc="extensor stretch at the open pose")


@dataclass(frozen=True)
class Mandrels:
    """Joint mandrel radii shared by flexor (inner side) and extensor (outer side)."""

    r1_mm: float = spec(check=_positive, doc="proximal joint mandrel radius")
    r2_mm: float = spec(check=_positive, doc="distal joint mandrel radius")
    constraint_r_mm: float = spec(3.0, check=_positive, doc="equal radii of the passive tendon's mandrels")
    fitted_r1_mm: float = spec(0.0, check=_non_negative,
                               doc="groove radius of the J1 mandrel fitted (a tuning-kit part); 0 = r1_mm")
    fitted_r2_mm: float = spec(0.0, check=_non_negative,
                               doc="groove radius of the J2 mandrel fitted (a tuning-kit part); 0 = r2_mm")

    @property
    def fitted_r1(self) -> float:
        """The J1 mandrel's groove radius as fitted (mm): the printed parts are built for r1_mm."""
        return self.fitted_r1_mm if self.fitted_r1_mm > 0 else self.r1_mm

    @property
    def fitted_r2(self) -> float:
        """The J2 mandrel's groove radius as fitted (mm)."""
        return self.fitted_r2_mm if self.fitted_r2_mm > 0 else self.r2_mm


@dataclass(frozen=True)
class Model:
    """Settings of the kinetic model and of the cost S (docs/model.md)."""

    f_close_n: float = spec(5.4, check=_positive, doc="parallel closing tendon force")
    f_envel_n: float = spec(20.0, check=_positive, doc="enveloping tendon force")
    mu: float = spec(0.3, check=_between(0.0, 2.0), doc="tendon friction coefficient (capstan)")
    flexor_entry: Vec2 = spec((0.0, 1.0), doc="travel direction of the flexor arriving at t0 from the motor (palm frame)")
    fingertip_theta1_deg: Vec2 = spec((20.0, 100.0), check=_range_pair(-30.0, 180.0), doc="first and last fingertip pose")
    fingertip_poses: int = spec(11, check=_between(2, 1000), doc="number of fingertip poses")
    enveloping_theta1_deg: Vec2 = spec((45.0, 85.0), check=_range_pair(0.0, 90.0), doc="first and last enveloping pose")
    enveloping_poses: int = spec(7, check=_between(2, 1000), doc="number of enveloping poses")
    dist_w: float = spec(1e-3, check=_positive, doc="width w of DIST")
    close_window: Vec2 = spec((1.0, 1.0), doc="closing force window as factors of f_close, [low, high]")
    close_window_samples: int = spec(1, check=_between(1, 50), doc="closing forces sampled over the window")
    close_window_mode: str = spec("worst", check=_one_of("worst", "mean"), doc="how closing terms combine over the window")


@dataclass(frozen=True)
class Behaviour:
    """Which behaviour conditions the kinetic search enforces (cadgen/kinetics/behaviour.py)."""

    require: bool = spec(True, doc="enforce opening, parallel closing and enveloping as constraints")
    min_margin: float = spec(0.02, check=_between(0.0, 1.0), doc="margin each condition must keep")
    no_snap_through: bool = spec(False, doc="also require a holding force that rises over the stroke")
    open_force_n: float = spec(1.0, check=_between(0.0, 1000.0),
                               doc="the finger must open fully while the tendon force is at most this")
    envelop_force_margin: float = spec(0.15, check=_between(0.0, 0.9),
                                       doc="the finger must envelop at (1 - this) x model.f_envel_n")
    envelop_poses_deg: PoseList = spec((), check=_contact_poses,
                                       doc="[theta1, theta2] or [theta1, theta2, lever_ratio] contact poses of the "
                                           "object set the finger must also envelop from, and hold at when the ratio "
                                           "is given (the dims stage writes them; [] = the model's poses only)")


@dataclass(frozen=True)
class Fabrication:
    """Print and assembly settings used by the geometry, catalog and BOM stages."""

    tendon_diameter_mm: float = spec(0.5, check=_between(0.05, 3.0), doc="flexor/extensor line diameter")
    channel_clearance_mm: float = spec(0.4, check=_between(0.0, 2.0), doc="added to the tendon diameter for channels")
    # Fits of bought parts in printed holes: diametral clearance of the CAD hole (measured across
    # the polygon's flats) over the part's nominal size. FDM holes print 0.1-0.2 mm undersized
    # (0.4 mm nozzle), so +0.1 grips a pin or bearing (press), +0.2 slides by hand (slip) and
    # +0.3 turns freely (running); cadgen.geometry.fits says where each number comes from.
    press_clearance_mm: float = spec(0.1, check=_between(-0.5, 1.0),
                                     doc="press fit (pin in its blind hole, bearing in its seat)")
    slip_clearance_mm: float = spec(0.2, check=_between(-0.5, 1.0),
                                    doc="slip fit (spring legs in their slots, nut in its trap, pin through a body)")
    running_clearance_mm: float = spec(0.3, check=_between(0.0, 1.5),
                                       doc="running fit (gap between turning bodies, spring coil in its pocket)")
    spring_od_room_mm: float = spec(6.0, check=_between(1.0, 30.0),
                                    doc="largest torsion-spring coil OD a joint's pocket takes")
    spring_body_room_mm: float = spec(11.5, check=_between(1.0, 60.0),
                                      doc="axial room for a torsion spring's wound body at each joint")
    min_wall_mm: float = spec(1.2, check=_between(0.4, 10.0), doc="minimum wall around channels, bores, pockets")
    max_boss_mm: float = spec(4.0, check=_between(0.0, 20.0), doc="how far a routing point may lie outside its bar")
    link_width_mm: float = spec(14.0, check=_between(4.0, 60.0), doc="finger width along the joint axes")
    # A stated requirement the catalog's buildable motors can meet: at 2 N per finger the paper's
    # design needs 41 N at a 4 mm spool (246 N·mm at a 1.5 safety factor), within the XL430-W250-T's
    # 280 N·mm; 10 N would need 896 N·mm, which no row with a known case hole pattern has
    # (docs/actuator.md).
    grip_force_n: float = spec(2.0, check=_between(0.1, 1000.0),
                               doc="grip force per finger the tendon line and actuator are sized for")
    bearing: str = spec("MR63", doc="joint bearing catalog id")
    material: str = spec("PLA", doc="print material")
    density_g_per_cm3: float = spec(1.24, check=_between(0.1, 10.0), doc="print material density")
    # Braided line running over a fixed surface is treated like a rope over a sheave: braided
    # ropes want a sheave diameter of at least 8 rope diameters (D/d >= 8), so the 0.5 mm default
    # line bends over surfaces of radius >= 2.0 mm (docs/fabrication.md).
    min_bend_radius_mm: float = spec(2.0, check=_between(0.1, 20.0),
                                     doc="smallest radius of a surface the flexor line bends over in a"
                                         " channel or exit (braided UHMWPE: D/d >= 8)")
    max_arm_error_mm: float = spec(0.2, check=_between(0.0, 10.0),
                                   doc="largest allowed difference between an as-built flexor moment"
                                       " arm and the model's, at any pose of both pose sets")
    # The simulation calls a fingertip grasp parallel within 2 deg (simulate.quasistatic).
    max_constraint_error_deg: float = spec(2.0, check=_between(0.0, 45.0),
                                           doc="largest allowed difference from 90 deg of theta1 + theta2"
                                               " as the routed constraint tendon holds it, over the fingertip range")


@dataclass(frozen=True)
class Parts:
    """Catalog part ids chosen for this design; "" means not chosen yet (the catalog stage picks)."""

    proximal_spring: str = spec("", doc="torsion spring at the proximal joint")
    distal_spring: str = spec("", doc="torsion spring at the distal joint")
    extensor_spring: str = spec("", doc="extension spring on the extensor tendon")
    tendon_line: str = spec("", doc="tendon line for flexor, extensor and constraint tendons")


def _non_empty(v: str) -> str | None:
    return None if v.strip() else "must be a non-empty string (\"auto\" or a catalog id)"


#: Robot mounting faces the bracket can carry (ISO 9409-1 designation: pitch circle, holes, thread).
ROBOT_FLANGES: tuple[str, ...] = ("ISO9409-1-50-4-M6", "ISO9409-1-40-4-M6", "none")


@dataclass(frozen=True)
class ActuatorSettings:
    """How the motor is chosen from templates/catalogs/actuators.csv and what it is mounted on."""

    part: str = spec("auto", check=_non_empty, doc='"auto" (lightest, or cheapest where priced) or a catalog id')
    safety_factor: float = spec(1.5, check=_between(1.0, 10.0),
                                doc="rated torque must be at least this times spool force x spool radius")
    spool_radius_min_mm: float = spec(4.0, check=_between(0.5, 100.0), doc="smallest spool radius (line centre)")
    spool_radius_max_mm: float = spec(15.0, check=_between(0.5, 100.0), doc="largest spool radius (line centre)")
    robot_flange: str = spec("ISO9409-1-50-4-M6", check=_one_of(*ROBOT_FLANGES),
                             doc="hole pattern of the bracket's robot mounting face")
    idler_bearing: str = spec("auto", check=_non_empty,
                              doc='"auto" or a flanged catalog bearing id: the idlers at the flexors\' run-out bends')


#: The approach depth choices besides a depth in mm (docs/dimensions.md, "Depth bands").
DEPTH_CHOICES: tuple[str, ...] = ("free", "palm")
MESH_UNITS: tuple[str, ...] = ("mm", "cm", "m", "in")
DepthChoice = str | float  # one of DEPTH_CHOICES or a depth in mm


def _depth_choice(v) -> str | None:
    if isinstance(v, str):
        return None if v in DEPTH_CHOICES else 'must be "free", "palm" or a depth in mm'
    return None if 0.0 <= v <= 1000.0 else 'must be "free", "palm" or a depth in mm between 0 and 1000'


@dataclass(frozen=True)
class ObjectSettings:
    """The object set the dimensions stage optimizes for, and how the objects must be held."""

    path: str = spec("", doc='a CSV, mesh (.stl/.obj/.ply) or folder of them, relative to the template; '
                             '"" = the paper\'s object space')
    units: str = spec("mm", check=_one_of(*MESH_UNITS), doc="length unit of the meshes of the set")
    depth: DepthChoice = spec("free", check=_depth_choice,
                                doc='approach depth: "free" (anywhere), "palm" (against the palm) or mm above the palm')
    min_depth_band_mm: float = spec(10.0, check=_between(0.0, 200.0),
                                    doc="an object counts as enveloped over at least this band of depths")


@dataclass(frozen=True)
class RobotLimits:
    """Size limits of the user's robot (0 = no limit); the dims search and the build check them."""

    max_open_width_mm: float = spec(0.0, check=_between(0.0, 10000.0),
                                    doc="largest overall width of the open fingers (outer faces, along the palm)")
    max_length_mm: float = spec(0.0, check=_between(0.0, 10000.0),
                                doc="largest length from the mounting face to the open fingertips")
    max_mass_g: float = spec(0.0, check=_between(0.0, 100000.0),
                             doc="largest mass of the gripper (printed parts and hardware, motor excluded)")

# Parameter vectors used by the optimizers. The order is a contract with stored results.
KINETIC_PARAMS: tuple[str, ...] = (
    "t0x", "t0y", "t1x", "t1y", "t2x", "t2y", "t3x", "t3y",
    "k1", "pretension1", "k2", "pretension2", "kl", "dl", "r1", "r2",
)
KINETIC_UNITS: dict[str, str] = {
    **{n: "mm" for n in KINETIC_PARAMS[:8]},
    "k1": "N·mm/rad", "pretension1": "rad", "k2": "N·mm/rad", "pretension2": "rad",
    "kl": "N/mm", "dl": "mm", "r1": "mm", "r2": "mm",
}
DIMENSION_PARAMS: tuple[str, ...] = ("L0", "w0", "L1", "w1", "L2", "w2")
DIMENSION_UNITS: dict[str, str] = {n: "mm" for n in DIMENSION_PARAMS}


@dataclass(frozen=True)
class Design:
    """A complete gripper design: what a template holds, validated."""

    name: str
    description: str
    dimensions: Dimensions
    routing: Routing
    springs: Springs
    mandrels: Mandrels
    model: Model = Model()
    behaviour: Behaviour = Behaviour()
    fabrication: Fabrication = Fabrication()
    parts: Parts = Parts()
    actuator: ActuatorSettings = ActuatorSettings()
    objects: ObjectSettings = ObjectSettings()
    robot: RobotLimits = RobotLimits()
    #: Search bounds by parameter name, as sorted (name, (low, high)) pairs so that a Design is
    #: hashable (derived geometry is cached per design); any mapping given is normalised.
    bounds: tuple[tuple[str, Vec2], ...] = ()
    source: str = "<memory>"

    def __post_init__(self) -> None:
        pairs = self.bounds.items() if isinstance(self.bounds, Mapping) else self.bounds
        object.__setattr__(self, "bounds", tuple(sorted((str(k), (float(v[0]), float(v[1]))) for k, v in pairs)))

    def bound(self, name: str, default: Vec2) -> Vec2:
        """The template's bounds of parameter ``name``, else ``default``."""
        return dict(self.bounds).get(name, default)

    # ---- parameter vectors -----------------------------------------------------------------
    def kinetic_vector(self) -> list[float]:
        """The 16 kinetic parameters in :data:`KINETIC_PARAMS` order."""
        r, s, m = self.routing, self.springs, self.mandrels
        return [
            *r.t0_mm, *r.t1_mm, *r.t2_mm, *r.t3_mm,
            s.k1_nmm_per_rad, s.pretension1_rad, s.k2_nmm_per_rad, s.pretension2_rad,
            s.extensor_rate_n_per_mm, s.extensor_pretension_mm, m.r1_mm, m.r2_mm,
        ]

    def dimension_vector(self) -> list[float]:
        """The 6 dimension parameters in :data:`DIMENSION_PARAMS` order."""
        d = self.dimensions
        return [d.palm_length_mm, d.palm_thickness_mm, d.proximal_length_mm,
                d.proximal_thickness_mm, d.distal_length_mm, d.distal_thickness_mm]

    def with_kinetic_vector(self, x, *, validate: bool = True) -> "Design":
        """A copy with the kinetic parameters replaced (``x`` in :data:`KINETIC_PARAMS` order)."""
        x = [float(v) for v in x]
        if len(x) != len(KINETIC_PARAMS):
            raise ValueError(f"expected {len(KINETIC_PARAMS)} kinetic parameters, got {len(x)}")
        new = dataclasses.replace(
            self,
            routing=Routing((x[0], x[1]), (x[2], x[3]), (x[4], x[5]), (x[6], x[7])),
            springs=Springs(x[8], x[9], x[10], x[11], x[12], x[13]),
            mandrels=dataclasses.replace(
                self.mandrels, r1_mm=x[14], r2_mm=x[15],
                # a mandrel fitted for other radii than the new ones is not this design's
                fitted_r1_mm=self.mandrels.fitted_r1_mm if x[14] == self.mandrels.r1_mm else 0.0,
                fitted_r2_mm=self.mandrels.fitted_r2_mm if x[15] == self.mandrels.r2_mm else 0.0),
        )
        if validate:
            check_design(new)
        return new

    def as_fitted(self) -> "Design":
        """The design the fitted mandrels make: r1 and r2 replaced by the fitted grooves' radii
        (what the finger does; the printed bodies stay those of r1_mm / r2_mm)."""
        m = self.mandrels
        if m.fitted_r1 == m.r1_mm and m.fitted_r2 == m.r2_mm:
            return self
        return dataclasses.replace(self, mandrels=dataclasses.replace(m, r1_mm=m.fitted_r1, r2_mm=m.fitted_r2))

    def with_dimension_vector(self, x, *, validate: bool = True) -> "Design":
        """A copy with the six link dimensions replaced (``x`` in :data:`DIMENSION_PARAMS` order)."""
        x = [float(v) for v in x]
        new = dataclasses.replace(self, dimensions=Dimensions(x[0], x[1], x[2], x[3], x[4], x[5]))
        if validate:
            check_design(new)
        return new

    def replace(self, **changes) -> "Design":
        """``dataclasses.replace`` followed by validation."""
        new = dataclasses.replace(self, **changes)
        check_design(new)
        return new

    # ---- serialisation ---------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The template tables (what :func:`design_from_dict` reads back)."""
        out: dict[str, Any] = {"design": {"name": self.name, "description": self.description}}
        for section in SECTIONS:
            value = getattr(self, section)
            out[section] = {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        if self.bounds:
            out["bounds"] = {k: list(v) for k, v in self.bounds}
        return out

    def to_toml(self) -> str:
        """Canonical TOML text: fixed section and key order, shortest round-trip floats."""
        return dump_toml(self.to_dict())

    def content_hash(self) -> str:
        """SHA-256 of the canonical TOML: identical designs hash identically wherever they came from."""
        return hashlib.sha256(self.to_toml().encode()).hexdigest()


SECTIONS: dict[str, type] = {
    "dimensions": Dimensions,
    "routing": Routing,
    "springs": Springs,
    "mandrels": Mandrels,
    "model": Model,
    "behaviour": Behaviour,
    "fabrication": Fabrication,
    "parts": Parts,
    "actuator": ActuatorSettings,
    "objects": ObjectSettings,
    "robot": RobotLimits,
}
REQUIRED_SECTIONS = ("dimensions", "routing", "springs", "mandrels")


def _plain(v: Any) -> Any:
    return [_plain(x) for x in v] if isinstance(v, tuple) else v


# --------------------------------------------------------------------------------------------
# Loading


def load_design(path: str | Path) -> Design:
    """Read and validate a TOML template (a path, or a packaged template's name such as
    ``default``). Raises DesignError (one line) on any problem."""
    p = resolve_template(path)
    where = str(p)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(where, "toml", str(exc).split("\n")[0], "the file must be valid TOML") from None
    except UnicodeDecodeError:
        raise DesignError(where, "file", "binary data", "the file must be UTF-8 TOML text") from None
    except OSError as exc:
        raise DesignError(where, "file", where, f"cannot be read ({exc.strerror or exc})") from None
    design = design_from_dict(data, where)
    check_limits(design)
    return design


def design_from_dict(data: Mapping[str, Any], where: str = "<memory>") -> Design:
    """Build a Design from parsed TOML tables, validating every field."""
    known = {"design", "bounds", *SECTIONS}
    for key in data:
        if key not in known:
            raise DesignError(where, key, data[key] if not isinstance(data[key], dict) else "[table]",
                              "unknown section; allowed: " + ", ".join(sorted(known)))
    meta = _table(data, "design", where, required=False)
    for key in meta:
        if key not in ("name", "description"):
            raise DesignError(where, f"design.{key}", meta[key], "unknown key; allowed: name, description")
    name = meta.get("name", Path(where).stem if where != "<memory>" else "design")
    description = meta.get("description", "")
    for key, val in (("name", name), ("description", description)):
        if not isinstance(val, str):
            raise DesignError(where, f"design.{key}", val, "must be a string")

    sections = {}
    for section, cls in SECTIONS.items():
        table = _table(data, section, where, required=section in REQUIRED_SECTIONS)
        sections[section] = _build(cls, table, section, where)

    bounds_table = _table(data, "bounds", where, required=False)
    bounds: dict[str, Vec2] = {}
    allowed = set(KINETIC_PARAMS) | set(DIMENSION_PARAMS)
    for key, val in bounds_table.items():
        if key not in allowed:
            raise DesignError(where, f"bounds.{key}", val,
                              "unknown parameter; allowed: " + ", ".join([*KINETIC_PARAMS, *DIMENSION_PARAMS]))
        pair = _coerce(val, Vec2, f"bounds.{key}", where)
        if not pair[0] < pair[1]:
            raise DesignError(where, f"bounds.{key}", val, "must be [low, high] with low < high")
        bounds[key] = pair

    design = Design(name=name, description=description, bounds=bounds, source=where, **sections)
    check_design(design)
    return design


def _table(data: Mapping[str, Any], key: str, where: str, *, required: bool) -> Mapping[str, Any]:
    if key not in data:
        if required:
            raise DesignError(where, key, None, "required section is missing")
        return {}
    table = data[key]
    if not isinstance(table, dict):
        raise DesignError(where, key, table, "must be a table ([" + key + "])")
    return table


def _build(cls: type, table: Mapping[str, Any], section: str, where: str):
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in table:
        if key not in fields:
            raise DesignError(where, f"{section}.{key}", table[key],
                              "unknown key; allowed: " + ", ".join(fields))
    values = {}
    for name, f in fields.items():
        dotted = f"{section}.{name}"
        if name not in table:
            if f.default is dataclasses.MISSING:
                raise DesignError(where, dotted, None, f"required field is missing ({f.metadata.get('doc', '')})")
            continue
        value = _coerce(table[name], f.type, dotted, where)
        check = f.metadata.get("check")
        if check is not None:
            problem = check(value)
            if problem:
                raise DesignError(where, dotted, table[name], problem)
        values[name] = value
    return cls(**values)


def _contact_pose(value: Any, dotted: str, where: str) -> tuple[float, ...]:
    """One contact pose: [theta1, theta2] deg, or [theta1, theta2, lever_ratio] with the distal
    contact's m1 / m2 (a finite number; cadgen/dimensions/hold.py)."""
    if isinstance(value, list) and len(value) == 3:
        pose = _coerce(value[:2], Vec2, dotted, where)
        ratio = value[2]
        if isinstance(ratio, bool) or not isinstance(ratio, (int, float)) or not math.isfinite(ratio):
            raise DesignError(where, dotted, value,
                              "the third value, the distal contact's lever ratio m1/m2, must be a finite number")
        return (*pose, float(ratio))
    if not isinstance(value, list) or len(value) != 2:
        raise DesignError(where, dotted, value, "each pose must be [theta1, theta2] or [theta1, theta2, lever_ratio]")
    return _coerce(value, Vec2, dotted, where)


def _coerce(value: Any, typ: Any, dotted: str, where: str) -> Any:
    """Check and convert one TOML value to the field's declared type."""
    if typ in (float, "float"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise DesignError(where, dotted, value, "must be a number")
        if not math.isfinite(value):
            raise DesignError(where, dotted, value, "must be a finite number")
        return float(value)
    if typ in (int, "int"):
        if isinstance(value, bool) or not isinstance(value, int):
            raise DesignError(where, dotted, value, "must be an integer")
        return value
    if typ in (bool, "bool"):
        if not isinstance(value, bool):
            raise DesignError(where, dotted, value, "must be true or false")
        return value
    if typ in (str, "str"):
        if not isinstance(value, str):
            raise DesignError(where, dotted, value, "must be a string")
        return value
    if typ == "DepthChoice":
        if isinstance(value, str):
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise DesignError(where, dotted, value, 'must be "free", "palm" or a depth in mm')
        return float(value)
    if typ in (Vec2, "Vec2"):
        if (not isinstance(value, list) or len(value) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            raise DesignError(where, dotted, value, "must be a pair of numbers [x, y]")
        if not all(math.isfinite(v) for v in value):
            raise DesignError(where, dotted, value, "must be finite numbers")
        return (float(value[0]), float(value[1]))
    if typ in (PoseList, "PoseList"):
        if not isinstance(value, list):
            raise DesignError(where, dotted, value, "must be a list of poses [[theta1, theta2(, lever_ratio)], ...]")
        return tuple(_contact_pose(v, dotted, where) for v in value)
    raise TypeError(f"unsupported field type {typ!r} for {dotted}")


# --------------------------------------------------------------------------------------------
# Cross-field rules


def check_design(d: Design) -> None:
    """Rules that involve more than one field: links that hold their joints and channels first
    (:mod:`cadgen.limits`), routing points on their links, mandrels that fit, routing points
    clear of the mandrels. A template read from a file also keeps the upper limits of
    :func:`cadgen.limits.check_limits` (see :func:`load_design`)."""
    check_link_sizes(d)
    where = d.source
    dim, rt, fab = d.dimensions, d.routing, d.fabrication
    links = {
        "t0_mm": ("palm", dim.palm_length_mm, dim.palm_thickness_mm),
        "t1_mm": ("proximal link", dim.proximal_length_mm, dim.proximal_thickness_mm),
        "t2_mm": ("proximal link", dim.proximal_length_mm, dim.proximal_thickness_mm),
        "t3_mm": ("distal link", dim.distal_length_mm, dim.distal_thickness_mm),
    }
    for key, (link, length, thick) in links.items():
        x, y = getattr(rt, key)
        if not -length - ROUND_MM <= x <= ROUND_MM:
            raise DesignError(where, f"routing.{key}", [x, y],
                              f"x must lie on the {link}: between {-length:g} and 0 mm")
        half = thick / 2 + fab.max_boss_mm
        if abs(y) > half + ROUND_MM:
            raise DesignError(where, f"routing.{key}", [x, y],
                              f"|y| must be at most {half:g} mm (half the {link}'s {thick:g} mm thickness"
                              f" plus fabrication.max_boss_mm = {fab.max_boss_mm:g})")
    m = d.mandrels
    for key, r, (a, b) in (
        ("r1_mm", m.r1_mm, ("palm", "proximal")),
        ("r2_mm", m.r2_mm, ("proximal", "distal")),
        ("constraint_r_mm", m.constraint_r_mm, ("proximal", "distal")),
    ):
        limit = min(getattr(dim, f"{a}_thickness_mm"), getattr(dim, f"{b}_thickness_mm")) / 2
        if r > limit + ROUND_MM:
            raise DesignError(where, f"mandrels.{key}", r,
                              f"must be at most {limit:g} mm (half the thinner of the {a} and {b} links)")
    check_routing_clearance(d)
    w = d.model.close_window
    if not 0 < w[0] <= w[1]:
        raise DesignError(where, "model.close_window", list(w), "must be [low, high] with 0 < low <= high")
    a = d.actuator
    if a.spool_radius_min_mm > a.spool_radius_max_mm:
        raise DesignError(where, "actuator.spool_radius_min_mm", a.spool_radius_min_mm,
                          f"must be at most actuator.spool_radius_max_mm = {a.spool_radius_max_mm:g}")
    e = d.model.flexor_entry
    if math.hypot(*e) == 0:
        raise DesignError(where, "model.flexor_entry", list(e), "must be a non-zero direction")


# --------------------------------------------------------------------------------------------
# Writing


def dump_toml(tables: Mapping[str, Mapping[str, Any]]) -> str:
    """Minimal deterministic TOML writer for the flat tables a template holds."""
    lines: list[str] = []
    for name, table in tables.items():
        if lines:
            lines.append("")
        lines.append(f"[{name}]")
        for key, value in table.items():
            lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"cannot write non-finite number {v!r} to TOML")
        text = repr(v)
        return text if any(c in text for c in ".eE") else text + ".0"
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


_TOML_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f",
                 "\r": "\\r"}


def _toml_string(text: str) -> str:
    """A TOML basic string that reads back as ``text``: quotes, backslashes and every control
    character (U+0000..U+001F, U+007F) escaped, everything else written as it is."""
    out = []
    for ch in text:
        if ch in _TOML_ESCAPES:
            out.append(_TOML_ESCAPES[ch])
        elif ch < " " or ch == "\x7f":
            out.append(f"\\u{ord(ch):04X}")
        elif "\ud800" <= ch <= "\udfff":
            raise ValueError(f"cannot write a lone surrogate (U+{ord(ch):04X}) to TOML")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


#: Significant digits of spring rates in a written design (a spring maker's catalog precision).
RATE_DIGITS = 4


def _round_value(name: str, value: float) -> float:
    if name.endswith(("_per_rad", "_per_mm")):
        return float(f"{value:.{RATE_DIGITS}g}") + 0.0
    if name.endswith("_rad"):
        return round(value, 5) + 0.0
    if name.endswith("_mm"):
        return round(value, 3) + 0.0  # + 0.0 turns -0.0 into 0.0
    return value


def manufacturing_rounded(design: Design) -> Design:
    """The design with its dimensions, routing points, springs and mandrels rounded to what can
    be made: lengths to :data:`ROUND_MM` (0.001 mm), angles to 1e-5 rad (``limits.ROUND_RAD``), rates
    to :data:`RATE_DIGITS` significant digits. Validated; the validity rules allow this much."""
    changes = {}
    for section in ("dimensions", "routing", "springs", "mandrels"):
        value = getattr(design, section)
        fields = {}
        for f in dataclasses.fields(value):
            v = getattr(value, f.name)
            fields[f.name] = (tuple(_round_value(f.name, c) for c in v) if isinstance(v, tuple)
                              else _round_value(f.name, v))
        changes[section] = dataclasses.replace(value, **fields)
    # What is made says which mandrels are fitted: the optimized ones unless others were.
    m = changes["mandrels"]
    changes["mandrels"] = dataclasses.replace(m, fitted_r1_mm=m.fitted_r1, fitted_r2_mm=m.fitted_r2)
    return design.replace(**changes)


def write_design(design: Design, path: str | Path) -> None:
    """Write a design as a template, atomically (temporary file, then rename)."""
    atomic.write_text(path, design.to_toml())
