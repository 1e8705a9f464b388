"""The idler at a flexor's run-out bend: two flanged ball bearings back to back (flanges outwards)
on a parallel pin pressed into a printed clevis that hangs from the bracket's top plate.

Idler frame: origin on the pin's axis at the idler's mid-plane; x in the bend plane towards the
drum side (the centre lies a line radius that way from the incoming line), y against the line's
incoming direction (up, towards the palm), z along the pin. The line lies in z = 0: it comes down
at x = -R, wraps the two outer rings (R = outer ring radius + half the line) and leaves along the
bend plane to its drum, between the flanges.

* Cheeks: two plates |z| in [gap, gap + cheek] with gap = bearing width + running clearance, each
  a disc round the pin joined by a bar up to the top plate. The bar stands on the side the line
  comes down (x in [-2 x cheek radius, 0]), behind the idler as seen from where the line leaves,
  so the runs of other lines towards the spool pass in front of it; it is as wide as the disc
  because the line's pull bends it across (docs/actuator.md gives the stress). The pin is the shortest catalog
  parallel pin of the bearing's bore that is pressed at least one diameter (and a minimum wall)
  into each cheek; the cheek's thickness makes its ends flush.
* Spacer bosses: on each cheek's inner face a ring of the running clearance's height and a
  diameter of bore + (outer diameter - bore) / 4 stands the cheek off the bearing: it bears on
  the inner ring only (its land is wider than a quarter of the section; ISO 15 gives no
  shoulder diameter, so this is the assumption), and the turning outer ring and flange clear
  the cheek by the running clearance.
* Pin hole: a press fit (``fabrication.press_clearance_mm``) through both cheeks and bosses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from manifold3d import Manifold, OpType

from ..catalog import load
from ..errors import StageError
from . import features as f
from .fits import hole_radius

#: Least pressed length of the pin in each cheek, in pin diameters.
PIN_PRESS_DIAMETERS = 1.0


@dataclass(frozen=True)
class IdlerLayout:
    """One idler placed in the palm frame (mm)."""

    finger: str
    bearing: load.Bearing
    pin: load.Pin
    centre: tuple[float, float, float]
    x_dir: tuple[float, float, float]
    y_dir: tuple[float, float, float]
    z_dir: tuple[float, float, float]
    line_radius_mm: float
    gap_half_mm: float
    cheek_mm: float
    cheek_radius_mm: float
    boss_d_mm: float
    pin_hole_r_mm: float
    bar_top_mm: float

    def to_palm(self) -> list[list[float]]:
        """3x4 affine map from the idler frame to the palm frame."""
        x, y, z, c = (np.array(v) for v in (self.x_dir, self.y_dir, self.z_dir, self.centre))
        return [[x[i], y[i], z[i], c[i]] for i in range(3)]

    @property
    def bearing_width_mm(self) -> float:
        """Both bearings side by side along the pin (mm)."""
        return 2 * self.bearing.width_mm

    def to_json(self) -> dict:
        b = self.bearing
        return {"finger": self.finger, "bearing": b.part_id, "bearings": 2, "pin": self.pin.part_id,
                "centre_mm": [round(float(v), 3) for v in self.centre],
                "axis": [round(float(v), 4) for v in self.z_dir], "line_radius_mm": round(self.line_radius_mm, 4),
                "flange_lip_mm": round((b.flange_od_mm - b.od_mm) / 2, 4),
                "slot_mm": round(2 * self.gap_half_mm, 4), "cheek_mm": round(self.cheek_mm, 4),
                "boss_d_mm": round(self.boss_d_mm, 4), "pin_hole_d_mm": round(2 * self.pin_hole_r_mm, 4)}


def idler_pin(bearing: load.Bearing, *, gap_half_mm: float, min_wall_mm: float) -> load.Pin:
    """The shortest catalog pin of the bearing's bore long enough to span the slot and be pressed
    ``PIN_PRESS_DIAMETERS`` diameters (and at least ``min_wall_mm``) into each cheek."""
    d = bearing.bore_mm
    need = 2 * gap_half_mm + 2 * max(PIN_PRESS_DIAMETERS * d, min_wall_mm)
    fits = [p for p in load.pins() if abs(p.diameter_mm - d) < 1e-9 and p.length_mm >= need - 1e-9]
    if not fits:
        raise StageError("build", f"idler on {bearing.part_id}: no catalog {d:g} mm parallel pin of length"
                                  f" >= {need:.1f} mm")
    return min(fits, key=lambda p: (p.length_mm, p.part_id))


def clevis_sizes(bearing: load.Bearing, *, running_clearance_mm: float, press_clearance_mm: float,
                 min_wall_mm: float) -> tuple[float, load.Pin, float, float, float]:
    """(slot half-width, pin, cheek thickness, pin hole vertex radius, cheek radius) of the
    clevis for this bearing (module)."""
    gap = bearing.width_mm + running_clearance_mm
    pin = idler_pin(bearing, gap_half_mm=gap, min_wall_mm=min_wall_mm)
    hole_r = hole_radius(pin.diameter_mm, press_clearance_mm)
    return gap, pin, (pin.length_mm - 2 * gap) / 2, hole_r, hole_r + 2 * min_wall_mm


def clevis_reach_mm(bearing: load.Bearing, *, line_radius_mm: float, running_clearance_mm: float,
                    press_clearance_mm: float, min_wall_mm: float) -> float:
    """How far the idler's clevis and turning flanges reach, in any direction across the line,
    from the incoming line (mm): the pin axis is a line radius away, and round it the larger of
    the cheek and the flange (with running clearance) and half the pin."""
    _, pin, _, _, cheek_r = clevis_sizes(bearing, running_clearance_mm=running_clearance_mm,
                                         press_clearance_mm=press_clearance_mm, min_wall_mm=min_wall_mm)
    flange_r = bearing.flange_od_mm / 2 + running_clearance_mm
    return line_radius_mm + math.hypot(max(cheek_r, flange_r), pin.length_mm / 2)


def idler_layout(*, finger: str, bearing: load.Bearing, centre, incoming, towards, line_radius_mm: float,
                 top_y_mm: float, running_clearance_mm: float, press_clearance_mm: float,
                 min_wall_mm: float) -> IdlerLayout:
    """The idler whose pin axis passes ``centre`` (palm frame), for a line arriving along
    ``incoming`` and bending towards ``towards`` (the bend plane's in-plane unit normal to the
    incoming line); its cheeks reach up to the plane y = ``top_y_mm``."""
    u = np.asarray(incoming, float) / np.linalg.norm(incoming)
    x = np.asarray(towards, float) / np.linalg.norm(towards)
    y = -u
    z = np.cross(x, y)
    gap, pin, cheek, hole_r, cheek_r = clevis_sizes(bearing, running_clearance_mm=running_clearance_mm,
                                                    press_clearance_mm=press_clearance_mm, min_wall_mm=min_wall_mm)
    c = np.asarray(centre, float)
    if y[1] < 1e-6:
        raise StageError("build", f"{finger} idler: the line does not come down onto it (incoming {u.round(3).tolist()})")
    bar_top = (top_y_mm - c[1]) / y[1] + 1.0
    return IdlerLayout(finger=finger, bearing=bearing, pin=pin, centre=tuple(float(v) for v in c),
                       x_dir=tuple(float(v) for v in x), y_dir=tuple(float(v) for v in y),
                       z_dir=tuple(float(v) for v in z), line_radius_mm=line_radius_mm, gap_half_mm=gap,
                       cheek_mm=cheek, cheek_radius_mm=cheek_r,
                       boss_d_mm=bearing.bore_mm + (bearing.od_mm - bearing.bore_mm) / 4, pin_hole_r_mm=hole_r,
                       bar_top_mm=bar_top)


def clevis(lay: IdlerLayout) -> tuple[Manifold, Manifold]:
    """(solid, cuts) of the idler's clevis in the palm frame: both cheeks with their bars and
    spacer bosses, and the pin hole."""
    L = lay
    g, t, rc = L.gap_half_mm, L.cheek_mm, L.cheek_radius_mm
    b_half = L.bearing.width_mm
    plate = Manifold.batch_boolean([f.prism(f.circle(0.0, 0.0, rc), 0.0, t),
                                    f.prism(f.rect(-2 * rc, 0.0, 0.0, L.bar_top_mm), 0.0, t)], OpType.Add)
    solids = [plate.translate((0.0, 0.0, g)), plate.translate((0.0, 0.0, -g - t)),
              f.zcyl(0.0, 0.0, L.boss_d_mm / 2, b_half, g + 0.01), f.zcyl(0.0, 0.0, L.boss_d_mm / 2, -g - 0.01, -b_half)]
    solid = Manifold.batch_boolean(solids, OpType.Add)
    hole = f.zcyl(0.0, 0.0, L.pin_hole_r_mm, -g - t - 0.1, g + t + 0.1)
    m = L.to_palm()
    return solid.transform(m), hole.transform(m)


def bearings_solid(lay: IdlerLayout, *, turning_only: bool = False) -> Manifold:
    """Both bearings in the palm frame: each an outer ring with its flange on the outer side, on
    an inner ring down to the bore (``turning_only``: the outer ring and flange only, from just
    outside the spacer boss: what must turn free)."""
    b = lay.bearing
    w, fw = b.width_mm, b.flange_width_mm or 0.0
    r_in = lay.boss_d_mm / 2 + 0.05 if turning_only else b.bore_mm / 2
    one = Manifold.batch_boolean([f.zcyl(0.0, 0.0, b.od_mm / 2, 0.0, w),
                                  f.zcyl(0.0, 0.0, b.flange_od_mm / 2, w - fw, w)], OpType.Add)
    one = one - f.zcyl(0.0, 0.0, r_in, -0.1, w + 0.1)
    pair = one + one.mirror((0.0, 0.0, 1.0))
    return pair.transform(lay.to_palm())


def pin_solid(lay: IdlerLayout) -> Manifold:
    """The pin in the palm frame, flush with both cheeks' outer faces."""
    half = lay.pin.length_mm / 2
    return f.zcyl(0.0, 0.0, lay.pin.diameter_mm / 2, -half, half).transform(lay.to_palm())


def line_on_idler(lay: IdlerLayout, points) -> dict:
    """How a line's arc sits on the idler: the largest deviation of its points from the line
    radius round the pin axis and from the mid-plane (mm)."""
    c, z = np.array(lay.centre), np.array(lay.z_dir)
    radial, plane = 0.0, 0.0
    for p in points:
        v = np.asarray(p, float) - c
        off = float(v @ z)
        radial = max(radial, abs(math.sqrt(max(float(v @ v) - off * off, 0.0)) - lay.line_radius_mm))
        plane = max(plane, abs(off))
    return {"radius_error_mm": radial, "mid_plane_error_mm": plane}
