"""Assembly pictures: an exploded view of one finger and one picture per joint showing where each
bought part goes (PNG, deterministic). Parts are drawn along their insertion direction, the
joint axis z, in the order they go in (:mod:`cadgen.geometry.assembly_check`)."""

from __future__ import annotations

import math
from pathlib import Path

from manifold3d import Manifold

from ..design import Design
from ..kinetics.travel import open_pose
from . import features as f
from .assembly import Assembly, joint_hardware
from .joint import Leg
from .parts import geometry, joint_legs
from .render import COLOURS, METAL, draw

#: Lift along z between the parts of a joint in the pictures (mm): spring, distal body, bearing, pin.
LIFT_MM = {"spring": 12.0, "distal": 28.0, "bearing": 46.0, "pin": 70.0, "mandrel": -18.0, "cam_plate": -34.0}
#: The constraint tendon's J2 cam plate (distal frame), screwed on from below after the link.
CAM_PLATE = "constraint_cam_j2"
SPRING_RGB = (0.75, 0.2, 0.2)
#: Half-size of the box a joint picture crops the two bodies to (mm).
CROP_MM = 13.0


def _at(solid: Manifold, x: float, y: float, angle_rad: float, lift: float = 0.0) -> Manifold:
    return solid.rotate((0.0, 0.0, math.degrees(angle_rad))).translate((x, y, lift))


def _leg(leg: Leg) -> Manifold:
    w = leg.wire_mm / 2
    box = f.prism(f.rect(leg.r0_mm, leg.r1_mm, -w, w), leg.z_mm - w, leg.z_mm + w)
    return box.rotate((0.0, 0.0, math.degrees(leg.angle_rad)))


def spring_with_legs(design: Design, assembly: Assembly, joint: str) -> Manifold:
    """The joint's spring (coil and both legs) at the open pose, in the proximal body's frame
    about the joint axis."""
    first, second = joint_legs(design, assembly.hardware, joint)
    theta = open_pose(design.model)[0 if joint == "proximal" else 1]
    coil = joint_hardware(design, assembly.hardware, joint)[f"{joint}_spring"]
    return coil + _leg(first) + _leg(second).rotate((0.0, 0.0, math.degrees(theta)))


def _joint_items(design: Design, assembly: Assembly, joint: str, crop: bool):
    """(solid, rgb, label) of a joint's bodies and hardware, exploded along z, in the frame of the
    joint's proximal body about the joint axis, the distal body at the open pose."""
    parts = {p.name: p.solid for p in assembly.printed}
    d = design.dimensions
    jx = d.palm_length_mm / 2 if joint == "proximal" else d.proximal_length_mm
    theta = open_pose(design.model)[0 if joint == "proximal" else 1]
    prox_name, dist_name = ("palm", "proximal_link") if joint == "proximal" else ("proximal_link", "distal_link")
    mandrel = "mandrel_j1" if joint == "proximal" else "mandrel_j2"
    prox = parts[prox_name].translate((-jx, 0.0, 0.0))
    dist = parts[dist_name].rotate((0.0, 0.0, math.degrees(theta)))
    if crop:
        box = Manifold.cube((2 * CROP_MM, 2 * CROP_MM, 200.0)).translate((-CROP_MM, -CROP_MM, -100.0))
        prox, dist = prox ^ box, dist ^ box
    hw = joint_hardware(design, assembly.hardware, joint)
    ids = _ids(assembly, joint)
    first, second = joint_legs(design, assembly.hardware, joint)
    return [
        (prox, COLOURS[prox_name], f"{prox_name}"),
        (spring_with_legs(design, assembly, joint).translate((0.0, 0.0, LIFT_MM["spring"])), SPRING_RGB,
         f"1 {ids['torsion_spring']}: coil and first leg into the seat (leg at {math.degrees(first.angle_rad):.0f} deg)"),
        (dist.translate((0.0, 0.0, LIFT_MM["distal"])), COLOURS[dist_name],
         f"2 {dist_name} down over it, second leg into the knuckle slot"),
        (_at(hw[f"{joint}_bearing"], 0.0, 0.0, theta, LIFT_MM["bearing"]), METAL,
         f"3 {ids['bearing']} into its seat, against the shoulder"),
        (hw[f"{joint}_pin"].translate((0.0, 0.0, LIFT_MM["pin"])), METAL,
         f"4 {ids['pin']} through bearing and spring into the blind hole"),
        *([(parts[mandrel].translate((0.0, 0.0, LIFT_MM["mandrel"])), COLOURS[mandrel],
            f"5 {mandrel} up into the pocket from the outer face, key in its slot")] if mandrel in parts else []),
        *([(_at(parts[CAM_PLATE], 0.0, 0.0, theta, LIFT_MM["cam_plate"]), COLOURS[CAM_PLATE],
            f"6 {CAM_PLATE} up onto the distal link's foot, two screws")]
          if joint == "distal" and CAM_PLATE in parts else []),
    ]


def _ids(assembly: Assembly, joint: str) -> dict[str, str]:
    out = {}
    for v in assembly.vitamins:
        if v.kind in ("bearing", "pin", "torsion_spring") and v.note.startswith(joint) and v.kind not in out:
            out[v.kind] = v.part_id
    return out


def render_joint(design: Design, assembly: Assembly, joint: str, path: Path) -> None:
    """One joint, its parts lifted along the axis in the order they go in, each labelled."""
    items = _joint_items(design, assembly, joint, crop=True)
    notes = []
    for solid, _rgb, label in items:
        box = solid.bounding_box()
        notes.append(((box[3] + 1.0, 0.0, (box[2] + box[5]) / 2), label))
    draw([(s, rgb) for s, rgb, _ in items], f"{design.name}: {joint} joint, parts in the order they go in (along -z)",
         path, elev=18.0, azim=-60.0, labels=("x (mm)", "y (mm)", "z, joint axis (mm)"), size=(9.0, 8.0),
         notes=notes)


def render_exploded_finger(design: Design, assembly: Assembly, path: Path) -> None:
    """The right finger straightened (theta1 = theta2 = 0) above the palm, each joint exploded
    along its axis: palm, springs, links, bearings and pins in the order they go in."""
    d = design.dimensions
    j1, L1 = d.palm_length_mm / 2, d.proximal_length_mm
    parts = {p.name: p.solid for p in assembly.printed}
    hw = assembly.hardware
    geo = geometry(design, hw)
    crop = Manifold.cube((j1 + geo.lay.knuckle_r_mm + 12.0, 80.0, 200.0)).translate((-12.0, -40.0, -100.0))
    step = LIFT_MM["distal"]
    items = [((parts["palm"] ^ crop).translate((0.0, 0.0, 0.0)), COLOURS["palm"], "palm")]
    for k, (joint, jx) in enumerate((("proximal", j1), ("distal", j1 + L1))):
        base = k * step
        h = joint_hardware(design, hw, joint)
        items.append((h[f"{joint}_spring"].translate((jx, 0.0, base + LIFT_MM["spring"] * 0.5)), SPRING_RGB,
                      f"{joint} spring"))
        items.append((h[f"{joint}_bearing"].translate((jx, 0.0, base + step + LIFT_MM["bearing"] - LIFT_MM["distal"])),
                      METAL, f"{joint} bearing"))
        items.append((h[f"{joint}_pin"].translate((jx, 0.0, base + step + LIFT_MM["pin"] - LIFT_MM["distal"])),
                      METAL, f"{joint} pin"))
        mandrel = "mandrel_j1" if joint == "proximal" else "mandrel_j2"
        if mandrel in parts:
            items.append((parts[mandrel].translate((jx, 0.0, base + LIFT_MM["mandrel"])), COLOURS[mandrel],
                          f"{joint} mandrel"))
    items.append((parts["proximal_link"].translate((j1, 0.0, step)), COLOURS["proximal_link"], "proximal_link"))
    items.append((parts["distal_link"].translate((j1 + L1, 0.0, 2 * step)), COLOURS["distal_link"], "distal_link"))
    if CAM_PLATE in parts:
        items.append((parts[CAM_PLATE].translate((j1 + L1, 0.0, step + LIFT_MM["cam_plate"])), COLOURS[CAM_PLATE],
                      "constraint cam plate"))
    notes = []
    for solid, _rgb, label in items:
        box = solid.bounding_box()
        notes.append((((box[0] + box[3]) / 2, box[4] + 2.0, box[5] + 1.0), label))
    draw([(s, rgb) for s, rgb, _ in items], f"{design.name}: one finger, exploded along the joint axes",
         path, elev=22.0, azim=-70.0, labels=("x (mm)", "y (mm)", "z, joint axes (mm)"), size=(10.0, 8.0),
         notes=notes)
