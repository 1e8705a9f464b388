"""Reading a user's object set: a CSV, a mesh file, or a folder of them (one entry point).

:func:`load_object_set` is the only function that turns a path into profiles; every command and
the pipeline call it, so a change of where sets come from (package data, other formats) is made
here once.

CSV: header ``name, shape, width_mm, height_mm, weight, source``, optionally followed by
``height_axis`` and ``mesh``. A row with a ``mesh`` (a path relative to the CSV) takes its
profile from that mesh (:mod:`.meshes`; shape, width and height are then left empty) with the
row's name, weight and ``height_axis`` (empty: the mesh's longest axis).

Mesh (``.stl``, ``.obj``, ``.ply``): one object, weight 1, named after the file; a sidecar
``<stem>.toml`` beside it may give ``name``, ``weight``, ``height_axis`` and ``units``.

Folder: every CSV and mesh file in it (not recursive), in name order.
"""

from __future__ import annotations

import codecs
import csv
import io
import math
import tomllib
from pathlib import Path

from ..design import Design
from ..errors import CadgenError
from .meshes import AXES, MESH_SUFFIXES, UNITS_MM, mesh_profile
from .objects import SHAPES, Profile, _check_profile, paper_object_space

CSV_COLUMNS = ("name", "shape", "width_mm", "height_mm", "weight", "source")
OPTIONAL_COLUMNS = ("height_axis", "mesh")
SIDECAR_KEYS = ("name", "weight", "height_axis", "units")


def load_object_set(path: str | Path, *, units: str = "mm") -> tuple[Profile, ...]:
    """The profiles of the object set at ``path`` (CSV, mesh or folder); ``units`` is the
    length unit of meshes that do not state their own."""
    p = Path(path)
    if units not in UNITS_MM:
        raise CadgenError(f"--units = {units!r}: must be one of {', '.join(UNITS_MM)}")
    if p.is_dir():
        files = sorted(f for f in p.iterdir() if f.is_file() and f.suffix.lower() in (".csv", *MESH_SUFFIXES))
        if not files:
            raise CadgenError(f"--objects = {str(path)!r}: the folder holds no .csv, "
                              f"{', '.join(MESH_SUFFIXES)} file")
        out: list[Profile] = []
        for f in files:
            out.extend(load_object_set(f, units=units))
        return tuple(out)
    if not p.is_file():
        raise CadgenError(f"--objects = {str(path)!r}: no such file or folder")
    suffix = p.suffix.lower()
    if suffix == ".csv":
        return load_objects(p, units=units)
    if suffix in MESH_SUFFIXES:
        return (_mesh_with_sidecar(p, units),)
    raise CadgenError(f"--objects = {str(path)!r}: unknown kind of file; allowed: a .csv, "
                      f"{', '.join(MESH_SUFFIXES)} file or a folder of them")


def _mesh_with_sidecar(path: Path, units: str) -> Profile:
    side = path.with_suffix(".toml")
    meta: dict = {}
    if side.is_file():
        try:
            meta = tomllib.loads(side.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise CadgenError(f"{side}: {str(exc).splitlines()[0]}: must be TOML text") from None
        for key in meta:
            if key not in SIDECAR_KEYS:
                raise CadgenError(f"{side}: {key} = {meta[key]!r}: unknown key; allowed: {', '.join(SIDECAR_KEYS)}")
    name = meta.get("name", path.stem)
    weight = meta.get("weight", 1.0)
    if not isinstance(name, str) or not name.strip():
        raise CadgenError(f"{side}: name = {name!r}: must be a non-empty string")
    if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not math.isfinite(weight) or weight < 0:
        raise CadgenError(f"{side}: weight = {weight!r}: must be a finite number >= 0")
    return mesh_profile(path, units=meta.get("units", units), height_axis=meta.get("height_axis"),
                        name=name, weight=float(weight))


#: Byte-order marks and the encodings they announce (UTF-32 first: its LE mark starts with UTF-16's).
_BOMS = ((codecs.BOM_UTF32_LE, "utf-32"), (codecs.BOM_UTF32_BE, "utf-32"), (codecs.BOM_UTF8, "utf-8-sig"),
         (codecs.BOM_UTF16_LE, "utf-16"), (codecs.BOM_UTF16_BE, "utf-16"))
#: Control characters a CSV's text may hold (tab, newlines, form feed); any other one means the
#: bytes are not text.
_TEXT_CONTROLS = frozenset("\t\n\r\f")


def csv_text(raw: bytes, where: str) -> str:
    """The text of a CSV file's bytes, as spreadsheets write them: with a byte-order mark (UTF-8,
    UTF-16 or UTF-32), else UTF-8, else Windows-1252 (Excel's "CSV" on Western systems; it maps
    nearly every byte, so it is tried last). Bytes that decode to control characters (NUL and
    the like) are binary data, not a CSV: one CadgenError line naming ``where``."""
    allowed = f"must be a CSV text file (UTF-8, UTF-16 with a byte-order mark, or Windows-1252) with header " \
              f"{', '.join(CSV_COLUMNS)}"
    for bom, encoding in _BOMS:
        if raw.startswith(bom):
            try:
                text = raw.decode(encoding)
            except UnicodeDecodeError:
                raise CadgenError(f"{where}: starts with a {encoding} byte-order mark but is not {encoding} "
                                  f"text: {allowed}") from None
            break
    else:
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            try:
                text = raw.decode("cp1252")
            except UnicodeDecodeError:
                raise CadgenError(f"{where}: binary data (bytes that are neither UTF-8 nor Windows-1252 "
                                  f"text): {allowed}") from None
    text = text.lstrip("\ufeff")
    bad = next((c for c in text if (c < " " or "\x7f" <= c <= "\x9f") and c not in _TEXT_CONTROLS), None)
    if bad is not None:
        raise CadgenError(f"{where}: binary data (control character U+{ord(bad):04X}): {allowed}")
    return text


def load_objects(csv_path: str | Path, *, units: str = "mm") -> tuple[Profile, ...]:
    """Read an object set CSV (see the module docstring)."""
    path = Path(csv_path)
    if not path.is_file():
        raise CadgenError(f"--objects = {str(csv_path)!r}: no such object CSV file")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CadgenError(f"--objects = {str(csv_path)!r}: cannot read it ({exc.strerror or exc})") from None
    text = csv_text(raw, f"--objects = {str(csv_path)!r}")
    with io.StringIO(text, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        names = tuple(h.strip() for h in header) if header else ()
        extra = names[len(CSV_COLUMNS):]
        if names[:len(CSV_COLUMNS)] != CSV_COLUMNS or any(c not in OPTIONAL_COLUMNS for c in extra) \
                or len(set(extra)) != len(extra):
            raise CadgenError(f"{csv_path}:1: header = {header!r}: must be {', '.join(CSV_COLUMNS)}, "
                              f"optionally followed by {' and/or '.join(OPTIONAL_COLUMNS)}")
        out = []
        for line, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            where = f"{csv_path}:{line}"
            if len(row) != len(names):
                raise CadgenError(f"{where}: {len(row)} columns: must have {len(names)} ({', '.join(names)})")
            cells = dict(zip(names, (c.strip() for c in row)))
            out.append(_row_profile(cells, path, where, units))
    if not out:
        raise CadgenError(f"{csv_path}: no objects: the file must hold at least one row")
    return tuple(out)


def _row_profile(cells: dict, path: Path, where: str, units: str) -> Profile:
    name, source = cells["name"], cells["source"]
    if not name:
        raise CadgenError(f"{where}: name = '': must not be empty")
    try:
        weight = float(cells["weight"])
    except ValueError:
        raise CadgenError(f"{where}: weight = {cells['weight']!r}: must be a number") from None
    axis = cells.get("height_axis", "") or None
    if axis is not None and axis not in AXES:
        raise CadgenError(f"{where}: height_axis = {axis!r}: must be one of {', '.join(AXES)} or empty")
    mesh = cells.get("mesh", "")
    if mesh:
        if not math.isfinite(weight) or weight < 0:
            raise CadgenError(f"{where}: weight = {weight!r}: must be a finite number >= 0")
        mesh_path = path.parent / mesh
        if not mesh_path.is_file():
            raise CadgenError(f"{where}: mesh = {mesh!r}: no such file next to {path.name}")
        return mesh_profile(mesh_path, units=units, height_axis=axis, name=name, weight=weight)
    numbers = []
    for field in ("width_mm", "height_mm"):
        try:
            numbers.append(float(cells[field]))
        except ValueError:
            raise CadgenError(f"{where}: {field} = {cells[field]!r}: must be a number") from None
    if cells["shape"] not in SHAPES:
        raise CadgenError(f"{where}: shape = {cells['shape']!r}: must be one of {', '.join(SHAPES)} "
                          "(or give a mesh)")
    _check_profile(cells["shape"], numbers[0], numbers[1], weight, where)
    return Profile(name, cells["shape"], numbers[0], numbers[1], weight, source)


def design_object_set(design: Design, path: str | Path | None = None,
                      units: str | None = None) -> tuple[tuple[Profile, ...], bool, str]:
    """(profiles, both_approaches, label) of the set a design is optimized for: ``path`` (the
    ``--objects`` option) if given, else the template's ``[objects] path`` (relative to the
    template), else the paper's object space (approached along the profile height only, as in
    the paper; a user's objects are tried along their height and their width)."""
    if path is None and design.objects.path:
        path = Path(design.source).parent / design.objects.path
    if path is None:
        return paper_object_space(), False, "the paper's object space (Sec. IV-A)"
    return load_object_set(path, units=units or design.objects.units), True, str(path)
