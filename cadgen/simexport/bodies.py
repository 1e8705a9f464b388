"""The gripper as a simulator sees it: rigid bodies with mass and inertia from the printed solids,
hinge joints with their stops and torsion springs, and the tendon routing points (mm, palm and
link frames of :mod:`cadgen.kinetics.finger`, right finger).

The MJCF and URDF writers both read this one description, so they cannot disagree. The left
finger is the right one turned 180 deg about the palm's y axis (:mod:`cadgen.geometry.assembly`):
its bodies use the same local coordinates, and what sits on the palm is mirrored by
:func:`mirror_palm_point`.

Masses and inertias are those of the printed solids at ``fabrication.density_g_per_cm3``; the
bought parts (pins, bearings, springs, pads) are not included (a few grams of steel; they move
the centre of mass by well under a millimetre and matter only dynamically).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from ..design import Design
from ..geometry.assembly import MOTOR_LEAD_MM, Assembly, bodies_with_mandrels
from ..geometry.export import mesh_arrays
from ..geometry.layout import PALM_BASE_DEPTH_MM, joint_layout
from ..kinetics.cost import design_lengths
from ..kinetics.finger import pose_set
from ..kinetics.torques import joint_torques
from ..simulate.finger import THETA1_MAX_DEG, THETA2_MAX_DEG, THETA2_MIN_DEG
from ..simulate.quasistatic import DEFAULT_CONTACT_MU

#: Sampled joint angles used to place each mandrel's side site (see :func:`side_direction`).
SIDE_SAMPLES = 61
#: Distance of a side site outside its mandrel's rim (mm).
SIDE_SITE_GAP_MM = 1.0
#: How far below the palm's bottom face the spool's tendon sites sit at rest (mm); the spool
#: stands for the motor's drum, MOTOR_LEAD_MM of flexor below the palm, and slides along -y.
SPOOL_DROP_MM = MOTOR_LEAD_MM
#: The printed parts a simulator moves.
#: Slack left in each flexor at the open pose so that the unloaded fingers rest on their stops
#: rather than on the cable (mm).
FLEXOR_SLACK_MM = 1e-3


@dataclass(frozen=True)
class Inertial:
    """Mass properties of one printed part in its own frame (g, mm, g·mm²)."""

    mass_g: float
    com_mm: tuple[float, float, float]
    inertia_gmm2: tuple[float, float, float, float, float, float]  # ixx iyy izz ixy ixz iyz about the com


@dataclass(frozen=True)
class Mandrel:
    """A joint mandrel the flexor may wrap (a disc on the body proximal to the joint)."""

    body: str  # "palm" or "proximal"
    centre_mm: tuple[float, float, float]
    radius_mm: float
    side_mm: tuple[float, float, float]  # side site: the flexor passes on this side


@dataclass(frozen=True)
class SimGripper:
    """Everything the simulator files need about one design (right finger, mm, rad, N)."""

    name: str
    lengths_mm: tuple[float, float, float]  # L0 (joint to joint), L1, L2
    thickness_mm: tuple[float, float, float]
    width_mm: float  # finger width along the joint axes
    open_theta: tuple[float, float]
    theta1_range: tuple[float, float]
    theta2_range: tuple[float, float]
    k_nmm_per_rad: tuple[float, float]
    springref_rad: tuple[float, float]  # spring torque -k (theta - springref)
    extensor_rate_n_per_mm: float
    extensor_arms_mm: tuple[float, float]  # r1, r2 (outer wraps: length grows r1 dtheta1 + r2 dtheta2)
    extensor_free_mm: float  # r1 theta1 + r2 theta2 at which the extensor goes slack
    constraint_r_mm: float
    # Flexor: palm exit -> t0 -> mandrel 1 -> t1 -> t2 -> mandrel 2 -> t3 (anchor).
    exit_mm: tuple[float, float, float]  # palm, where the flexor leaves the palm's bottom face
    t0_mm: tuple[float, float, float]  # palm frame
    t1_mm: tuple[float, float, float]  # proximal body frame (J1 at the origin)
    t2_mm: tuple[float, float, float]
    t3_mm: tuple[float, float, float]  # distal body frame (J2 at the origin)
    mandrel1: Mandrel
    mandrel2: Mandrel
    spool_site_mm: tuple[float, float, float]  # spool body frame at rest (= palm frame)
    flexor_open_mm: float  # spool site to t3 at the open pose, spool at rest
    travel_mm: float  # spool travel the joint ranges can use (limit of the spool slide)
    inertials: dict  # part name -> Inertial
    meshes: dict  # part name -> (vertices (V, 3) mm, faces (F, 3)) in the part's frame
    pad_mu: float
    mu: float  # tendon friction of the kinetic model (not representable at MuJoCo sites)
    flexor_entry: tuple[float, float]


def mirror_palm_point(p) -> tuple[float, float, float]:
    """A palm-frame point of the right finger moved to the left finger (180 deg about y)."""
    return (-float(p[0]), float(p[1]), -float(p[2]))


def inertial(vertices: np.ndarray, faces: np.ndarray, density_g_per_cm3: float) -> Inertial:
    """Mass, centre of mass and inertia tensor about it of a closed mesh (mm) of uniform density."""
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    mesh.density = density_g_per_cm3 * 1e-3  # g/mm³
    i = mesh.moment_inertia
    return Inertial(float(mesh.mass), tuple(float(v) for v in mesh.center_mass),
                    (float(i[0, 0]), float(i[1, 1]), float(i[2, 2]),
                     float(i[0, 1]), float(i[0, 2]), float(i[1, 2])))


def side_direction(a_of, b_of, angles) -> np.ndarray:
    """Unit vector (2,) in the mandrel's body frame on the side the flexor must pass.

    ``a_of(angle)``, ``b_of(angle)`` give the flexor points before and after the joint in that
    frame. The kinetic model keeps the joint on the string's right, so the string runs on the left
    of its travel direction; the side site points along the mean left normal over the joint range
    (MuJoCo wraps on the side-site side and lets a string pass straight while the segment's
    closest approach to the axis lies on that side)."""
    normals = []
    for phi in angles:
        u = np.asarray(b_of(phi), float) - np.asarray(a_of(phi), float)
        u /= np.linalg.norm(u)
        normals.append((-u[1], u[0]))
    n = np.mean(normals, axis=0)
    return n / np.linalg.norm(n)


def _rot(phi: float, p) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([c * p[0] - s * p[1], s * p[0] + c * p[1]])


def sim_gripper(design: Design, assembly: Assembly) -> SimGripper:
    """The simulator description of ``design`` as built in ``assembly``."""
    meshes = {name: mesh_arrays(s) for name, s in bodies_with_mandrels(design, assembly).items()}
    design = design.as_fitted()  # the tendons wrap the mandrels that are fitted
    d, r, s, m = design.dimensions, design.routing, design.springs, design.mandrels
    L0, L1, L2 = d.palm_length_mm, d.proximal_length_mm, d.distal_length_mm
    ps = pose_set(design.model)
    th_open = (ps.open_theta1, ps.open_theta2)
    lo1, hi1 = th_open[0], math.radians(THETA1_MAX_DEG)
    lo2, hi2 = math.radians(THETA2_MIN_DEG), math.radians(THETA2_MAX_DEG)
    z = joint_layout(design, assembly.hardware.bearing).z_flexor
    j1 = np.array([L0 / 2, 0.0])
    t0 = j1 + np.array(r.t0_mm)
    t1 = np.array([L1 + r.t1_mm[0], r.t1_mm[1]])
    t2 = np.array([L1 + r.t2_mm[0], r.t2_mm[1]])
    t3 = np.array([L2 + r.t3_mm[0], r.t3_mm[1]])
    e = np.array(design.model.flexor_entry, float)
    e /= np.linalg.norm(e)
    bottom = -d.palm_thickness_mm / 2 - PALM_BASE_DEPTH_MM
    exit_ = t0 - e * (t0[1] - bottom) / max(e[1], 1e-6)
    spool = exit_ - np.array([0.0, SPOOL_DROP_MM])  # straight below: the spool slides along -y

    # Side sites: J1's on the palm (t0 fixed, t1 turning with theta1), J2's on the proximal link
    # (t2 fixed, t3 turning with theta2 about J2).
    a1 = np.linspace(lo1, hi1, SIDE_SAMPLES)
    n1 = side_direction(lambda _p: t0 - j1, lambda p: _rot(p, t1), a1)
    a2 = np.linspace(lo2, hi2, SIDE_SAMPLES)
    n2 = side_direction(lambda _p: t2 - np.array([L1, 0.0]), lambda p: _rot(p, t3), a2)
    side1 = j1 + n1 * (m.r1_mm + SIDE_SITE_GAP_MM)
    side2 = np.array([L1, 0.0]) + n2 * (m.r2_mm + SIDE_SITE_GAP_MM)

    # Flexor length at the open pose (kinetic path t0..t3) and the spool travel over the ranges.
    params = np.array(design.kinetic_vector())
    g1, g2 = np.meshgrid(np.linspace(lo1, hi1, 45), np.linspace(lo2, hi2, 45))
    th1 = np.concatenate([[th_open[0]], g1.ravel()])
    th2 = np.concatenate([[th_open[1]], g2.ravel()])
    lengths = joint_torques(params, design_lengths(design), th1, th2, mu=0.0,
                            entry=design.model.flexor_entry, open_theta=th_open).flexor_length[0]
    flexor_open = float(np.linalg.norm(exit_ - spool) + np.linalg.norm(t0 - exit_) + lengths[0])
    travel = float(lengths[0] - lengths.min())

    dens = design.fabrication.density_g_per_cm3
    return SimGripper(
        name=design.name,
        lengths_mm=(L0, L1, L2),
        thickness_mm=(d.palm_thickness_mm, d.proximal_thickness_mm, d.distal_thickness_mm),
        width_mm=design.fabrication.link_width_mm,
        open_theta=th_open, theta1_range=(lo1, hi1), theta2_range=(lo2, hi2),
        k_nmm_per_rad=(s.k1_nmm_per_rad, s.k2_nmm_per_rad),
        springref_rad=(th_open[0] - s.pretension1_rad, th_open[1] - s.pretension2_rad),
        extensor_rate_n_per_mm=s.extensor_rate_n_per_mm,
        extensor_arms_mm=(m.r1_mm, m.r2_mm),
        extensor_free_mm=m.r1_mm * th_open[0] + m.r2_mm * th_open[1] - s.extensor_pretension_mm,
        constraint_r_mm=m.constraint_r_mm,
        exit_mm=(float(exit_[0]), float(exit_[1]), z),
        t0_mm=(float(t0[0]), float(t0[1]), z),
        t1_mm=(float(t1[0]), float(t1[1]), z),
        t2_mm=(float(t2[0]), float(t2[1]), z),
        t3_mm=(float(t3[0]), float(t3[1]), z),
        mandrel1=Mandrel("palm", (float(j1[0]), 0.0, z), m.r1_mm, (float(side1[0]), float(side1[1]), z)),
        mandrel2=Mandrel("proximal", (L1, 0.0, z), m.r2_mm, (float(side2[0]), float(side2[1]), z)),
        spool_site_mm=(float(spool[0]), float(spool[1]), z),
        flexor_open_mm=flexor_open + FLEXOR_SLACK_MM,
        travel_mm=travel,
        inertials={name: inertial(v, f, dens) for name, (v, f) in meshes.items()},
        meshes=meshes,
        pad_mu=DEFAULT_CONTACT_MU,
        mu=design.model.mu,
        flexor_entry=tuple(float(v) for v in e),
    )
