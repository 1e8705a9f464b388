"""Independent check: every object the coverage calls enveloped envelops over >= 10 mm of depth.

Usage:
  python bench/envelop_check.py OUT_DIR                  (a `cadgen gripper` output: design.json,
                                                          design.toml)
  python bench/envelop_check.py --template T [--objects PATH] [--units U]

The check does not use cadgen's closing code (closed-form rotating-bar contacts, Minkowski
sweeps): it closes the right finger by brute force. The object is a dense cloud of boundary
points (every 0.2 mm of its outline; circles 720 points), a link its segment with a radius;
a gap is the smallest point-segment distance minus the radius. The proximal angle steps from the
open pose (0.25 deg, then 0.005 deg inside the first bracket) until the proximal bar touches,
the distal bar (upright, parallel closing) touches or the fingers reach x = 0; then the distal
link steps from upright until it touches or its tip reaches x = 0. Enveloping: proximal first,
at theta1 >= 45 deg, distal contact before the tip reaches x = 0, theta1 + theta2 >= 110 deg,
and the object clear of the open fingers. Both contacts must be reached within the joints'
stops (the physical finger's, cadgen/kinetics/travel.py, which the simulator uses): the parallel
closing (theta2 = 90 deg - theta1) ends at the proximal stop or the distal joint's straight
stop, and the distal link flexes at most to theta2 = THETA2_MAX_DEG.

The grasp must also hold, checked here by its own statics: at the contact pose the nearest cloud
point to each link gives that contact's normal (from the object towards the link) and point;
with the design's joint torques (the kinetics model, cadgen/kinetics/torques.py, as the simulator
uses) at (1 - behaviour.envelop_force_margin) x f_envel and at f_envel, the frictionless contact
forces that balance them, lambda_d = -tau2 / m2 and lambda_p = -(tau1 + lambda_d m1) / m_p (m the
moments of the unit normals about the joints), must both be >= 0: otherwise the proximal link
lifts off and the fingertip slides onto the distal stop.

For each object called enveloped, the reported band [lo, hi] must be >= MIN_BAND_MM wide and
every depth lo, lo + 2, ..., hi (and hi itself) must envelop here. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

from cadgen.design import load_design
from cadgen.dimensions.coverage import evaluate
from cadgen.dimensions.objectset import design_object_set
from cadgen.kinetics.cost import CostConfig, design_lengths
from cadgen.kinetics.torques import joint_torques
from cadgen.kinetics.travel import THETA1_MAX_DEG, THETA2_MAX_DEG, THETA2_MIN_DEG

MIN_BAND_MM = 10.0
EDGE_STEP_MM = 0.2
CIRCLE_POINTS = 720
# The hold's contact normals come from a finer outline of curved objects: a chord of the 720-point
# circle turns its normal by up to 0.25 deg, enough to flip a grasp whose proximal contact force
# is 0.3 % of the distal one (circle 89 at its band bottom on make gripper's design: -0.0099 N at
# 720 points, >= 0 at 2880 and 11520).
HOLD_OUTLINE_FACTOR = 16
DEPTH_STEP_MM = 2.0
COARSE_DEG, FINE_DEG = 0.25, 0.005


def outline(obj: dict, circle_points: int = CIRCLE_POINTS) -> np.ndarray:
    """Boundary points (P, 2) about the centre of an object as the coverage JSON describes it,
    turned when it was approached along its width; curved outlines with ``circle_points`` points
    (an ellipse four times as many)."""
    w, h = obj["width_mm"], obj["height_mm"]
    shape = obj["shape"]
    if shape == "circle":
        t = np.linspace(0, 2 * math.pi, circle_points, endpoint=False)
        pts = np.stack([w / 2 * np.cos(t), w / 2 * np.sin(t)], axis=1)
    elif shape == "ellipse":
        t = np.linspace(0, 2 * math.pi, 4 * circle_points, endpoint=False)
        pts = np.stack([w / 2 * np.cos(t), h / 2 * np.sin(t)], axis=1)
    else:
        if shape == "rectangle":
            corners = np.array([[w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2], [-w / 2, -h / 2]])
        else:
            corners = np.array(obj["vertices_mm"], dtype=float)
        nxt = np.roll(corners, -1, axis=0)
        pts = np.concatenate([a + np.linspace(0, 1, max(int(np.hypot(*(b - a)) / EDGE_STEP_MM), 2),
                                              endpoint=False)[:, None] * (b - a) for a, b in zip(corners, nxt)])
    if obj["approach"] == "width":
        pts = pts[:, ::-1]
        if shape == "polygon":  # turned and made symmetric about x = 0, as the coverage does
            both = np.concatenate([pts, pts * [-1, 1]])
            both -= (both.max(axis=0) + both.min(axis=0)) / 2
            pts = outline({"shape": "polygon", "width_mm": 0, "height_mm": 0, "approach": "height",
                           "vertices_mm": both[ConvexHull(both).vertices]})
    return pts


def _gaps(pts, ax, ay, bx, by, radius):
    """Smallest distance (per segment, arrays (A,)) from the points to segments a-b, minus radius."""
    dx, dy = (bx - ax)[:, None], (by - ay)[:, None]
    px, py = pts[None, :, 0] - ax[:, None], pts[None, :, 1] - ay[:, None]
    length2 = np.maximum(dx * dx + dy * dy, 1e-12)
    t = np.clip((px * dx + py * dy) / length2, 0.0, 1.0)
    return np.sqrt(np.min((px - t * dx) ** 2 + (py - t * dy) ** 2, axis=1)) - radius


def _first(events, lo, hi):
    """Smallest angle in [lo, hi] at which any of events(angles) -> (bool array) is true, by a
    coarse then a fine grid; hi if none."""
    grid = np.arange(lo, hi + 1e-12, math.radians(COARSE_DEG))
    hit = np.flatnonzero(events(grid))
    if not len(hit):
        return hi
    k = hit[0]
    if k == 0:
        return grid[0]
    fine = np.arange(grid[k - 1], grid[k] + 1e-12, math.radians(FINE_DEG))
    return fine[np.flatnonzero(events(fine))[0]]


def _nearest(pts, ax, ay, bx, by):
    """(point on the segment a-b nearest the outline, unit normal from the outline towards it).
    The outline is the closed polyline through the cloud's points (in order), so a flat face
    gives its exact normal: the nearest pair is a cloud point against the segment or an end of
    the segment against an outline edge."""
    a, b = np.array([ax, ay]), np.array([bx, by])
    d = b - a
    t = np.clip(((pts - a) @ d) / max(d @ d, 1e-12), 0.0, 1.0)
    q = a + t[:, None] * d
    diff = q - pts
    dist = np.hypot(diff[:, 0], diff[:, 1])
    k = int(np.argmin(dist))
    best, point, normal = dist[k], q[k], diff[k]
    e = np.roll(pts, -1, axis=0) - pts
    length2 = np.maximum(np.einsum("ij,ij->i", e, e), 1e-12)
    for end in (a, b):
        u = np.clip(np.einsum("ij,ij->i", end - pts, e) / length2, 0.0, 1.0)
        off = end - (pts + u[:, None] * e)
        de = np.hypot(off[:, 0], off[:, 1])
        j = int(np.argmin(de))
        if de[j] < best:
            best, point, normal = de[j], end, off[j]
    return point, normal / np.hypot(*normal)


def holds(design, torques, j1, j2, prox, dist) -> tuple[bool, str]:
    """The statics of the grasp (module docstring): ``prox`` / ``dist`` (point, normal) of the two
    contacts, ``torques`` [(tau1, tau2), ...] at the check forces."""
    cross = lambda r, n: r[0] * n[1] - r[1] * n[0]  # noqa: E731
    m_p = cross(prox[0] - j1, prox[1])
    m1, m2 = cross(dist[0] - j1, dist[1]), cross(dist[0] - j2, dist[1])
    for (t1, t2), force in zip(torques, _check_forces(design)):
        lam_d = -t2 / m2 if m2 < 0 else -np.inf
        lam_p = -(t1 + lam_d * m1) / m_p if m_p < 0 else -np.inf
        if not (lam_d >= 0 and lam_p >= 0):
            return False, (f"the grasp does not hold at {force:g} N: contact forces proximal {lam_p:.3g} N, "
                           f"distal {lam_d:.3g} N (the proximal link lifts off)")
    return True, "enveloped"


def _check_forces(design):
    f = design.model.f_envel_n
    return (1.0 - design.behaviour.envelop_force_margin) * f, f


def _torques(design, t1: float, t2: float):
    cfg = CostConfig.from_model(design.model)
    ps = cfg.poses
    tq = joint_torques(np.array(design.kinetic_vector(), dtype=float)[None], design_lengths(design),
                       np.array([t1]), np.array([t2]), mu=cfg.mu, entry=cfg.entry,
                       open_theta=(ps.open_theta1, ps.open_theta2))
    return [tuple(float(np.ravel(v)[0]) for v in tq.moving(f)) for f in _check_forces(design)]


def envelops(dims, theta_open: float, pts: np.ndarray, depth_mm: float, design=None,
             hold_pts: np.ndarray | None = None) -> tuple[bool, str]:
    """Brute-force closing of the right finger on the object with its lowest point depth_mm
    above the palm face; with ``design``, the grasp must also hold under its torques, its contact
    normals taken from ``hold_pts`` (the same outline, finer; default ``pts``)."""
    L0, w0, L1, w1, L2, w2 = dims
    obj = pts + [0.0, w0 / 2 - pts[:, 1].min() + depth_mm]
    a = L0 / 2

    def prox(t1):
        t1 = np.atleast_1d(t1)
        return _gaps(obj, np.full_like(t1, a), np.zeros_like(t1), a + L1 * np.cos(t1), L1 * np.sin(t1), w1 / 2)

    def dist(t1):
        t1 = np.atleast_1d(t1)
        jx, jy = a + L1 * np.cos(t1), L1 * np.sin(t1)
        return _gaps(obj, jx, jy, jx, jy + L2, w2 / 2)

    if prox(theta_open)[0] <= 0 or dist(theta_open)[0] <= 0:
        return False, "overlaps the open finger"
    reach = max(w1, w2) / 2
    # Parallel closing ends where a joint stops it: theta1 at its stop or theta2 straight.
    t_end = min(math.radians(THETA1_MAX_DEG), math.pi / 2 - math.radians(THETA2_MIN_DEG))
    t_meet = _first(lambda t: a + L1 * np.cos(t) - reach <= 0, theta_open, math.pi)
    t_prox = _first(lambda t: prox(t) <= 0, theta_open, min(t_meet, t_end))
    t_dist = _first(lambda t: dist(t) <= 0, theta_open, t_prox)
    if not (t_prox <= t_dist and t_prox < t_meet) or prox(t_prox)[0] > 0:
        return False, "no proximal contact first within the joint stops"
    if t_prox < math.radians(45.0):
        return False, f"theta1 {math.degrees(t_prox):.2f} < 45"
    jx, jy = a + L1 * math.cos(t_prox), L1 * math.sin(t_prox)

    def distal(phi):
        phi = np.atleast_1d(phi)
        tx, ty = jx + L2 * np.cos(phi), jy + L2 * np.sin(phi)
        return tx, _gaps(obj, np.full_like(phi, jx), np.full_like(phi, jy), tx, ty, w2 / 2)

    stop = t_prox + math.radians(THETA2_MAX_DEG)  # phi at the distal joint's stop
    p_tip = _first(lambda p: distal(p)[0] - w2 / 2 <= 0, math.pi / 2, stop)
    tip_first = distal(p_tip)[0][0] - w2 / 2 <= 0
    p_dist = _first(lambda p: distal(p)[1] <= 0, math.pi / 2, p_tip)
    if distal(p_dist)[1][0] > 0 or (tip_first and not p_dist < p_tip):
        return False, (f"no distal contact before the tip reaches the middle or theta2 reaches "
                       f"{THETA2_MAX_DEG:g} deg")
    if p_dist < math.radians(110.0):
        return False, f"theta1 + theta2 {math.degrees(p_dist):.2f} < 110"
    if design is None:
        return True, "enveloped"
    tx, ty = jx + L2 * math.cos(p_dist), jy + L2 * math.sin(p_dist)
    fine = obj if hold_pts is None else hold_pts + [0.0, w0 / 2 - hold_pts[:, 1].min() + depth_mm]
    prox_c = _nearest(fine, a, 0.0, jx, jy)
    dist_c = _nearest(fine, jx, jy, tx, ty)
    return holds(design, _torques(design, t_prox, p_dist - t_prox), np.array([a, 0.0]), np.array([jx, jy]),
                 prox_c, dist_c)


def check(design, coverage: dict) -> dict:
    dims = design.dimension_vector()
    theta_open = math.radians(design.model.fingertip_theta1_deg[0])
    checked, failures = 0, []
    for o in coverage["objects"]:
        if not o["enveloped"]:
            continue
        checked += 1
        lo, hi = o["depth_band_mm"]
        if hi - lo < MIN_BAND_MM - 1e-9:
            failures.append({"name": o["name"], "reason": f"reported band {hi - lo:.2f} mm < {MIN_BAND_MM:g}"})
            continue
        pts = outline(o)
        fine = outline(o, HOLD_OUTLINE_FACTOR * CIRCLE_POINTS) if o["shape"] in ("circle", "ellipse") else pts
        for depth in [*np.arange(lo, hi, DEPTH_STEP_MM), hi]:
            ok, why = envelops(dims, theta_open, pts, float(depth), design, hold_pts=fine)
            if not ok:
                failures.append({"name": o["name"], "depth_mm": round(float(depth), 3), "reason": why})
    return {"checked": checked, "failures": failures}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", nargs="?")
    ap.add_argument("--template")
    ap.add_argument("--objects")
    ap.add_argument("--units")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if args.out_dir:
        out = Path(args.out_dir)
        design = load_design(out / "design.toml")
        doc = json.loads((out / "design.json").read_text())
        # The final design's coverage (the snap stage's), else the dimensions stage's.
        coverage = doc["snap"].get("objects") or doc["dimensions"]["objects"]["result"]
        label = str(out)
    elif args.template:
        design = load_design(args.template)
        profiles, both, label = design_object_set(design, args.objects, args.units)
        coverage = evaluate(design, profiles, both_approaches=both, depth=design.objects.depth,
                            min_band_mm=design.objects.min_depth_band_mm, hold=True).to_json()
    else:
        ap.error("give OUT_DIR or --template")
    result = check(design, coverage)
    for f in result["failures"]:
        print(f"FAIL {f}")
    print(f"{label}: {result['checked']} objects called enveloped, {len(result['failures'])} failures "
          f"({time.perf_counter() - t0:.1f} s)")
    print(json.dumps({"source": label, "enveloped_objects": result["checked"],
                      "failures": len(result["failures"]), "ok": not result["failures"],
                      "wall_s": round(time.perf_counter() - t0, 2)}))
    sys.exit(0 if not result["failures"] else 1)


if __name__ == "__main__":
    main()
