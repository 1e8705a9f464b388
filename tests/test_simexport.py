"""The simulator files: gripper.xml's moment arms, springs and limits are cadgen's model, the URDF
parses with a standard parser and carries the same limits and masses, files are reproducible."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from cadgen.design import load_design
from cadgen.errors import CadgenError
from cadgen.geometry.assembly import bodies_with_mandrels
from cadgen.outdir import MANIFEST
from cadgen.parts import assemble
from cadgen.kinetics.cost import design_lengths
from cadgen.kinetics.torques import joint_torques
from cadgen.simexport.files import SIM_FILES, export_folder
from cadgen.simexport.ramp import tendon_jacobian

from .conftest import TEMPLATES

SIDES = ("right", "left")


def _wrapping_t0():
    """The default template with t0 below the joint line, so that the flexor wraps mandrel 1 at
    part of the poses (no template does)."""
    d = load_design(TEMPLATES / "default.toml")
    return dataclasses.replace(d, routing=dataclasses.replace(d.routing, t0_mm=(-10.0, -6.0)))


DESIGNS = {"default": lambda: load_design(TEMPLATES / "default.toml"),
           "velo-paper": lambda: load_design(TEMPLATES / "velo-paper.toml"),
           "wrapping-t0": _wrapping_t0}


@pytest.fixture(scope="module", params=sorted(DESIGNS))
def exported(request, tmp_path_factory):
    design = DESIGNS[request.param]()
    out = tmp_path_factory.mktemp(request.param) / "sim"
    export_folder(design, out)
    return design, out, mujoco.MjModel.from_xml_path(str(out / "gripper.xml"))


def _poses(model, n=20, seed=0):
    rng = np.random.default_rng(seed)
    lo1, hi1 = model.jnt_range[model.joint("right_j1").id]
    lo2, hi2 = model.jnt_range[model.joint("right_j2").id]
    return np.column_stack([rng.uniform(lo1, hi1, n), rng.uniform(lo2, hi2, n)])


def _set(model, data, theta1, theta2, spool=0.0):
    data.qpos[:] = 0.0
    for side in SIDES:
        data.qpos[model.joint(f"{side}_j1").qposadr[0]] = theta1
        data.qpos[model.joint(f"{side}_j2").qposadr[0]] = theta2
    data.qpos[model.joint("spool").qposadr[0]] = spool
    mujoco.mj_forward(model, data)


def _model_torques(design, theta):
    open_theta = (math.radians(design.model.fingertip_theta1_deg[0]),
                  math.pi / 2 - math.radians(design.model.fingertip_theta1_deg[0]))
    return joint_torques(np.array(design.kinetic_vector()), design_lengths(design), theta[:, 0], theta[:, 1],
                         mu=0.0, entry=design.model.flexor_entry, open_theta=open_theta)


def test_flexor_moment_arms_are_the_model_arms_at_20_poses(exported):
    """-dL/dq of each flexor from MuJoCo's tendon Jacobian, and from central differences of its
    length, equal cadgen's frictionless arms (free1, free2) to 1e-6 mm."""
    design, _out, model = exported
    data = mujoco.MjData(model)
    theta = _poses(model)
    tq = _model_torques(design, theta)
    h = 1e-7
    for k, (t1, t2) in enumerate(theta):
        want = np.array([tq.free1[0, k], tq.free2[0, k]])
        _set(model, data, t1, t2)
        J = tendon_jacobian(model, data)
        for side in SIDES:
            row = J[model.tendon(f"{side}_flexor").id]
            dofs = [model.joint(f"{side}_j{i}").dofadr[0] for i in (1, 2)]
            np.testing.assert_allclose(-row[dofs] * 1e3, want, atol=1e-6)
        fd = []
        for dt in ((h, 0.0), (0.0, h)):
            _set(model, data, t1 + dt[0], t2 + dt[1])
            up = data.ten_length[model.tendon("right_flexor").id]
            _set(model, data, t1 - dt[0], t2 - dt[1])
            down = data.ten_length[model.tendon("right_flexor").id]
            fd.append(-(up - down) / (2 * h) * 1e3)
        np.testing.assert_allclose(fd, want, atol=1e-5)


def test_the_poses_cover_wrapped_and_straight_flexors():
    """The designs above put each joint's flexor both on and off its mandrel at the 20 poses."""
    seen = {1: set(), 2: set()}
    for make in DESIGNS.values():
        design = make()
        from cadgen.simexport.bodies import sim_gripper

        sim = sim_gripper(design, assemble(design, with_drive=False))
        rng = np.random.default_rng(0)
        theta = np.column_stack([rng.uniform(*sim.theta1_range, 20), rng.uniform(*sim.theta2_range, 20)])
        tq = _model_torques(design, theta)
        seen[1] |= set(tq.wrapped1[0].tolist())
        seen[2] |= set(tq.wrapped2[0].tolist())
    assert seen == {1: {True, False}, 2: {True, False}}


def test_springs_and_extensor_are_the_model_passive_torques(exported):
    """At rest, MuJoCo's passive forces (joint stiffness + the extensor's one-sided tendon spring)
    equal cadgen's passive torques, including poses where the extensor is slack."""
    design, _out, model = exported
    data = mujoco.MjData(model)
    theta = _poses(model, seed=1)
    # Reach far outside the joint ranges too, where the extensor (12 mm of pretension) goes slack.
    theta[:4] = np.radians([[-100.0, -150.0], [-120.0, -170.0], [-90.0, -200.0], [-60.0, -100.0]])
    tq = _model_torques(design, theta)
    assert (tq.extensor_force[0] == 0).any() and (tq.extensor_force[0] > 0).any()
    for k, (t1, t2) in enumerate(theta):
        _set(model, data, t1, t2)
        for side in SIDES:
            got = [data.qfrc_passive[model.joint(f"{side}_j{i}").dofadr[0]] * 1e3 for i in (1, 2)]
            np.testing.assert_allclose(got, [tq.passive1[0, k], tq.passive2[0, k]], atol=1e-6)


def test_passive_constraint_is_a_one_sided_limit_at_90_degrees(exported):
    _design, _out, model = exported
    data = mujoco.MjData(model)
    for side in SIDES:
        t = model.tendon(f"{side}_passive")
        assert model.tendon_limited[t.id]
        hi = model.tendon_range[t.id][1]
        for total_deg, taut in ((85.0, True), (90.0, None), (95.0, False), (200.0, False)):
            _set(model, data, math.radians(40.0), math.radians(total_deg - 40.0))
            length = data.ten_length[t.id]
            if taut is None:
                assert length == pytest.approx(hi, abs=1e-12)
            else:
                assert (length > hi) == taut
            assert length > model.tendon_range[t.id][0]  # the lower limit is never reached


def test_gripper_xml_has_the_parts_a_checker_looks_for(exported):
    _design, out, model = exported
    assert model.nu == 1 and model.actuator(0).name == "spool"
    names = {model.tendon(i).name for i in range(model.ntendon)}
    assert names == {f"{s}_{k}" for s in SIDES for k in ("flexor", "extensor", "passive")}
    for side in SIDES:
        assert model.tendon(f"{side}_flexor").id in range(model.ntendon)
        assert model.tendon_stiffness[model.tendon(f"{side}_extensor").id] > 0
        for i in (1, 2):
            assert model.jnt_stiffness[model.joint(f"{side}_j{i}").id] > 0
    # cadgen export lists what it wrote in the folder's manifest, beside the files themselves.
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()) == sorted([*SIM_FILES, MANIFEST])


def test_masses_are_the_solids_at_the_material_density(exported):
    design, _out, model = exported
    parts = bodies_with_mandrels(design, assemble(design, with_drive=False))  # the bodies carry their fitted mandrels
    rho = design.fabrication.density_g_per_cm3 * 1e-6  # kg/mm³
    for body, part in (("palm", "palm"), ("right_proximal", "proximal_link"), ("left_distal", "distal_link")):
        # The mass comes from the solid's mesh, whose vertices manifold3d hands out as float32
        # (relative rounding 6e-8 per coordinate, so a volume error of a few 1e-7), against the
        # solid's own volume in double precision; gripper.xml writes 9 significant digits.
        assert model.body(body).mass[0] == pytest.approx(parts[part].volume() * rho, rel=1e-6)


def test_urdf_parses_and_its_limits_and_masses_match_the_mjcf(exported):
    from urdf_parser_py.urdf import URDF

    _design, out, model = exported
    robot = URDF.from_xml_string((out / "gripper.urdf").read_text())
    assert robot.get_root() == "palm"
    assert {j.name for j in robot.joints} == {f"{s}_j{i}" for s in SIDES for i in (1, 2)}
    for j in robot.joints:
        assert j.type == "revolute"
        lo, hi = model.jnt_range[model.joint(j.name).id]
        assert (j.limit.lower, j.limit.upper) == pytest.approx((lo, hi), abs=1e-9)
    for link in robot.links:
        assert link.inertial.mass == pytest.approx(model.body(link.name).mass[0], rel=1e-8)
        assert (out / link.visual.geometry.filename).is_file()
    text = (out / "gripper.urdf").read_text()
    assert "cannot hold" in text and "tendons" in text and "springs" in text


def test_urdf_kinematics_place_the_joints_like_the_mjcf(exported):
    """The URDF's joint origins give the same joint positions as MuJoCo at the open pose."""
    from urdf_parser_py.urdf import URDF

    design, out, model = exported
    robot = URDF.from_xml_string((out / "gripper.urdf").read_text())
    origin = {j.name: j.origin for j in robot.joints}
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    palm = data.body("palm")
    R, p0 = palm.xmat.reshape(3, 3), palm.xpos
    for side in SIDES:
        jpos = R.T @ (data.xanchor[model.joint(f"{side}_j1").id] - p0)
        np.testing.assert_allclose(jpos, origin[f"{side}_j1"].xyz, atol=1e-9)
    assert origin["left_j1"].rpy == pytest.approx([0.0, math.pi, 0.0])
    assert origin["right_j2"].xyz == pytest.approx([design.dimensions.proximal_length_mm * 1e-3, 0.0, 0.0])


def test_export_is_byte_identical_and_keeps_what_it_did_not_write(tmp_path):
    design = load_design(TEMPLATES / "default.toml")
    a, b = tmp_path / "a", tmp_path / "b"
    export_folder(design, a)
    (a / "notes.txt").write_text("mine")
    with pytest.raises(CadgenError, match="--force"):  # a folder holding someone else's file
        export_folder(design, a)
    export_folder(design, a, force=True)
    export_folder(design, b)
    assert (a / "notes.txt").read_text() == "mine"
    for rel in SIM_FILES:
        assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel


def test_export_command_bad_template_is_one_line_exit_2(tmp_path):
    res = subprocess.run([sys.executable, "-m", "cadgen", "export", str(tmp_path / "missing.toml"),
                          "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert res.returncode == 2
    assert len(res.stderr.strip().splitlines()) == 1 and "missing.toml" in res.stderr
    assert not (tmp_path / "o").exists()


def test_verify_command_bad_template_is_one_line_exit_2(tmp_path):
    res = subprocess.run([sys.executable, "-m", "cadgen", "verify", str(tmp_path / "missing.toml")],
                         capture_output=True, text=True)
    assert res.returncode == 2
    assert len(res.stderr.strip().splitlines()) == 1 and "missing.toml" in res.stderr


def test_renders_are_drawn_with_depth_or_fall_back_with_one_line(tmp_path):
    """MuJoCo's offscreen renderer draws the assembly (open, closed, grasping) and each part; where
    no OpenGL context can be made, matplotlib draws them and one line says so."""
    from cadgen.simexport.render import render_all

    design = load_design(TEMPLATES / "default.toml")
    export_folder(design, tmp_path / "sim")
    lines = []
    names, how = render_all(design, tmp_path / "sim" / "gripper.xml", tmp_path / "render",
                            grasp=("circle:60", (math.radians(70.0), math.radians(60.0))), log=lines.append)
    assert how in ("mujoco", "matplotlib")
    assert (len(lines) == 1) == (how == "matplotlib")
    expected = {"assembly_open.png", "assembly_closed.png", "palm.png", "proximal_link.png", "distal_link.png"}
    if how == "mujoco":
        expected.add("assembly_grasp_circle60.png")
    assert set(names) == expected
    import matplotlib.image

    for name in names:
        img = matplotlib.image.imread(tmp_path / "render" / name)
        assert img.shape[0] > 100 and img[..., :3].std() > 0.02, name  # not a blank frame
