"""The idler at each flexor's run-out bend: which catalog bearing it is made of and what it costs
in tension.

Each flexor leaves the palm's bottom face downwards and must turn into the horizontal plane of
its spool drum (the motor's axis is vertical under the palm). A printed bend there is a capstan:
the tension grows by exp(mu x wrap), x1.60 for a quarter turn at mu = 0.3. Instead the line
wraps an **idler**: two flanged ball bearings back to back on a parallel pin (flanges outwards),
so the line runs on the turning outer rings between two flanges and cannot walk off.

Bearing rule (:func:`select_idler_bearing`): a flanged row whose flange rises at least one line
diameter above the outer ring (the line lies wholly below the rim), whose line radius
(outer ring radius + half the line) is at least ``fabrication.min_bend_radius_mm``, and whose bore
a catalog parallel pin fits; the smallest outer diameter wins (the least room under the palm),
then the id.

Tension factor (:func:`idler_tension_factor`): a rolling bearing's friction moment is
M = mu_b x P x d / 2 with P the load on it and d its bore (SKF "Rolling bearings" catalogue,
"Estimating the frictional moment", table 1: mu_b = 0.0015 for open deep groove ball bearings;
Koyo's table gives 0.0010-0.0015; roymech.org "Bearing friction": start-up friction up to twice
the running value). The idler starts from rest at every grasp and turns slowly, so cadgen takes
twice SKF's figure, :data:`ROLLING_FRICTION_MU`; ZZ shields do not touch the inner ring and add
no seal friction. With both tensions about T, P = 2 T sin(wrap / 2), and the moment balance on
the idler (line radius R) gives T_drum = T_palm (1 + mu_b 2 sin(wrap / 2) d / (2 R)).
"""

from __future__ import annotations

import math

from ..errors import CadgenError
from . import load

#: Rolling friction coefficient of the idler's ball bearings, referred to the bore (module).
ROLLING_FRICTION_MU = 0.003
#: Where :data:`ROLLING_FRICTION_MU` comes from (said in the BOM and the report).
ROLLING_FRICTION_SOURCE = ("2 x SKF's mu = 0.0015 for deep groove ball bearings (M = mu P d / 2, SKF Rolling"
                           " bearings catalogue, Estimating the frictional moment; start-up up to twice the"
                           " running value, roymech.org Bearing friction)")
#: Bearings per idler (back to back, flanges outwards).
BEARINGS_PER_IDLER = 2


def idler_line_radius_mm(bearing: load.Bearing, line_diameter_mm: float) -> float:
    """Radius of the line's centre round the idler: the outer ring's radius + half the line (mm)."""
    return bearing.od_mm / 2 + line_diameter_mm / 2


def flange_lip_mm(bearing: load.Bearing) -> float:
    """How far the bearing's flange rises above its outer ring (mm); 0 for a plain ring."""
    if bearing.flange_od_mm is None:
        return 0.0
    return (bearing.flange_od_mm - bearing.od_mm) / 2


def _reason(b: load.Bearing, *, line_diameter_mm: float, min_bend_radius_mm: float) -> str | None:
    if b.flange_od_mm is None:
        return "no flange (the line would walk off)"
    lip = flange_lip_mm(b)
    if lip < line_diameter_mm - 1e-9:
        return f"flange rises {lip:.2f} mm, less than the {line_diameter_mm:g} mm line"
    r = idler_line_radius_mm(b, line_diameter_mm)
    if r < min_bend_radius_mm - 1e-9:
        return f"line radius {r:.2f} mm is below fabrication.min_bend_radius_mm = {min_bend_radius_mm:g}"
    if not any(abs(p.diameter_mm - b.bore_mm) < 1e-9 for p in load.pins()):
        return f"no catalog parallel pin of its {b.bore_mm:g} mm bore"
    return None


def select_idler_bearing(*, line_diameter_mm: float, min_bend_radius_mm: float, part: str = "auto") -> load.Bearing:
    """The idler's bearing by the rule of the module; ``part`` a catalog id takes that row (still
    checked). CadgenError in one line when nothing, or the named row, passes."""
    if part != "auto":
        b = load.bearing(part)
        why = _reason(b, line_diameter_mm=line_diameter_mm, min_bend_radius_mm=min_bend_radius_mm)
        if why:
            raise CadgenError(f"idler bearing {part}: {why}")
        return b
    passing = [b for b in load.bearings()
               if _reason(b, line_diameter_mm=line_diameter_mm, min_bend_radius_mm=min_bend_radius_mm) is None]
    if not passing:
        raise CadgenError(f"idler bearing: no flanged catalog bearing has a flange rising >= {line_diameter_mm:g} mm"
                          f" and a line radius >= {min_bend_radius_mm:g} mm on a catalog pin")
    return min(passing, key=lambda b: (b.od_mm, b.width_mm, b.part_id))


def idler_tension_factor(*, bore_mm: float, line_radius_mm: float, wrap_rad: float,
                         mu: float = ROLLING_FRICTION_MU) -> float:
    """T_drum / T_palm for a line wrapping an idler by ``wrap_rad`` (module)."""
    if not (line_radius_mm > 0 and bore_mm > 0 and 0 <= wrap_rad <= math.pi + 1e-12):
        raise CadgenError(f"idler: bore {bore_mm:g} mm, line radius {line_radius_mm:g} mm, wrap {wrap_rad:g} rad:"
                          " need bore, radius > 0 and 0 <= wrap <= pi")
    return 1.0 + mu * 2.0 * math.sin(wrap_rad / 2) * bore_mm / (2.0 * line_radius_mm)
