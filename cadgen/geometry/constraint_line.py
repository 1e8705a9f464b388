"""The routed constraint tendon against the written parts: the line crosses no wall (mm, rad).

At every pose of the fingertip range (:mod:`cadgen.geometry.constraint_path`: theta2 = 90 deg -
theta1, where the constraint is taut) the line of :mod:`cadgen.geometry.constraint_cams` is laid
out in the palm frame: from the anchor screw's axis along the palm's run to the J1 cam, round the
cam to the tangent point, the free span under the proximal link (its planes differ by a fraction
of a millimetre: z changes linearly along it), round the J2 cam to the tie and out along the tie
bore to the cam plate's edge. Points along it, and rings of the line's radius (less a hair) about
them, must lie outside the solid of every part the line passes: the palm and its J1 puck, the
proximal link and its J2 puck, the distal link and the cam plate, each measured on its mesh in its
own frame. The cams are touched, not entered: the ring points on the cam side lie a hair outside.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh

from ..design import Design
from ..errors import StageError
from .constraint_cams import ConstraintLayout, constraint_layout
from .constraint_path import SAMPLES_PER_DEG
from .inside import contains
from .validate import rings as ring_sets

#: Spacing of the samples along the line (mm) and along its arcs (rad).
STEP_MM = 0.5
ARC_STEP_RAD = math.radians(3.0)
#: How much smaller than the line's radius the rings are (mm): touching a cam is not a crossing.
RING_INSET_MM = 0.02
#: Points per ring.
RING_POINTS = 8


def _arc(r: float, a0: float, a1: float) -> np.ndarray:
    n = max(2, int(math.ceil(abs(a1 - a0) / ARC_STEP_RAD)) + 1)
    a = np.linspace(a0, a1, n)
    return np.column_stack([r * np.cos(a), r * np.sin(a)])


def _seg(p, q) -> np.ndarray:
    p, q = np.asarray(p, float), np.asarray(q, float)
    n = max(2, int(math.ceil(float(np.linalg.norm(q - p)) / STEP_MM)) + 1)
    return p + np.outer(np.linspace(0.0, 1.0, n), q - p)


def line_pieces(cl: ConstraintLayout, j1_x: float, L1: float, theta1: float, theta2: float,
                tie_length_mm: float) -> list[tuple[str, np.ndarray]]:
    """(where, points (n, 3) in the palm frame) of the right finger's constraint line at a pose."""
    rc = cl.rc_mm
    c1, s1 = math.cos(theta1), math.sin(theta1)
    j1 = np.array([j1_x, 0.0])
    j2 = j1 + L1 * np.array([c1, s1])
    t12 = theta1 + theta2

    def rot(a, pts):
        c, s = math.cos(a), math.sin(a)
        return np.asarray(pts) @ np.array([[c, s], [-s, c]])

    def lift(pts, z):
        return np.column_stack([pts, np.broadcast_to(z, (len(pts),))])

    depart = np.array(cl.rim(cl.depart_rad))
    run = _seg(cl.anchor_xy, depart) + j1
    wrap1 = _arc(rc, cl.depart_rad, math.pi / 2 + theta1) + j1
    a = j1 + rot(theta1, [[0.0, rc]])[0]
    b = j2 + rot(theta1, [[0.0, rc]])[0]
    span = _seg(a, b)
    z_span = cl.z_j1 + (cl.z_j2 - cl.z_j1) * np.linspace(0.0, 1.0, len(span))
    wrap2 = j2 + rot(t12, _arc(rc, math.pi / 2 - theta2, cl.tie_rad))
    tie0 = np.array(cl.rim(cl.tie_rad))
    tie = j2 + rot(t12, _seg(tie0, tie0 + cl.tie_dir * tie_length_mm))
    return [("the run from the anchor screw", lift(run, cl.z_j1)), ("the J1 cam", lift(wrap1, cl.z_j1)),
            ("the free span along the proximal link", np.column_stack([span, z_span])),
            ("the J2 cam", lift(wrap2, cl.z_j2)), ("the tie bore", lift(tie, cl.z_j2))]


#: The parts each piece of the line runs past (the others are out of its reach at any pose).
_J1 = ("palm", "mandrel_j1", "proximal_link")
_J2 = ("proximal_link", "mandrel_j2", "distal_link", "constraint_cam_j2")
NEAR = {"the run from the anchor screw": _J1, "the J1 cam": _J1,
        "the free span along the proximal link": _J1 + _J2[1:], "the J2 cam": _J2, "the tie bore": _J2}


def _to_frame(pts: np.ndarray, origin, angle: float) -> np.ndarray:
    """Palm-frame points into a body frame whose origin is ``origin`` (palm frame) and whose x axis
    is turned by ``angle``."""
    c, s = math.cos(angle), math.sin(angle)
    d = pts[:, :2] - np.asarray(origin)[None, :]
    return np.column_stack([d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c, pts[:, 2]])


def check_constraint_line(design: Design, geo, meshes: dict[str, trimesh.Trimesh]) -> dict:
    """The gate: the constraint line crosses no part at any pose of the fingertip range (see the
    module docstring); otherwise one line naming the part, the piece of the line and the pose.
    Returns what was checked."""
    cl = constraint_layout(design, geo)
    d = design.dimensions
    j1_x, L1 = d.palm_length_mm / 2, d.proximal_length_mm
    r = design.fabrication.tendon_diameter_mm / 2 - RING_INSET_MM
    tie_length = math.sqrt(max(cl.plate_r_mm ** 2 - cl.rc_mm ** 2, 0.0)) - r
    a, b = design.model.fingertip_theta1_deg
    n = max(2, int(round((b - a) * SAMPLES_PER_DEG)) + 1)
    checked = 0
    for t1 in np.radians(np.linspace(a, b, n)):
        t2 = math.pi / 2 - t1
        j2 = np.array([j1_x + L1 * math.cos(t1), L1 * math.sin(t1)])
        frames = {"palm": ((0.0, 0.0), 0.0), "mandrel_j1": ((j1_x, 0.0), 0.0),
                  "proximal_link": ((j1_x, 0.0), t1),
                  "mandrel_j2": ((j1_x + (L1 * math.cos(t1)), L1 * math.sin(t1)), t1),
                  "distal_link": (tuple(j2), t1 + t2), "constraint_cam_j2": (tuple(j2), t1 + t2)}
        for where, pts in line_pieces(cl, j1_x, L1, t1, t2, tie_length):
            axes = np.gradient(pts, axis=0)
            rings = np.vstack([pts, ring_sets(pts, axes, r, RING_POINTS)])
            for part, (origin, angle) in frames.items():
                if part not in meshes or part not in NEAR[where]:
                    continue
                local = _to_frame(rings, origin, angle)
                inside = contains(meshes[part], local)
                checked += len(local)
                if inside.any():
                    p = rings[int(np.argmax(inside))]
                    raise StageError("build", f"constraint tendon: {where} runs through the {part.replace('_', ' ')}"
                                              f" at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) mm (palm frame) at"
                                              f" theta1 = {math.degrees(t1):.1f} deg, theta2 ="
                                              f" {math.degrees(t2):.1f} deg")
    return {"poses": n, "points_checked": checked}
