"""The constraint tendon's cams and run in the built parts: the line crosses no wall at any pose
of the fingertip range, and a part standing in its way is named by the gate."""


import pytest

from cadgen.errors import StageError
from cadgen.geometry import features as f
from cadgen.geometry.constraint_cams import constraint_layout
from cadgen.geometry.constraint_line import check_constraint_line
from cadgen.geometry.parts import geometry
from cadgen.geometry.validate import check_solid


@pytest.fixture(scope="module")
def velo(velo_built):
    design, asm, solids, meshes = velo_built
    return design, geometry(design, asm.hardware), dict(solids), dict(meshes)


def test_the_line_clears_every_part_over_the_fingertip_range(velo):
    design, geo, _solids, meshes = velo
    out = check_constraint_line(design, geo, meshes)
    assert out["poses"] == 21  # (100 - 20) deg x 0.25 per deg + 1


def test_a_cam_plate_without_its_groove_is_named(velo):
    # The J2 cam plate with its groove filled in: the line would have to run through it.
    design, geo, solids, meshes = velo
    cl = constraint_layout(design, geo)
    s = cl.slot_mm / 2
    filler = f.zcyl(0.0, 0.0, cl.plate_r_mm - 0.05, cl.z_j2 - s - 0.05, cl.z_j2 + s + 0.05)
    meshes = dict(meshes, constraint_cam_j2=check_solid("constraint_cam_j2", solids["constraint_cam_j2"] + filler))
    with pytest.raises(StageError) as exc:
        check_constraint_line(design, geo, meshes)
    msg = str(exc.value)
    assert "constraint tendon:" in msg and "runs through the constraint cam j2" in msg and "theta1 = 20.0" in msg


def test_a_palm_without_the_fan_is_named(velo):
    # The palm with the J1 fan filled back in above the joint: the free span leaving the cam at
    # theta1 = 100 deg crosses it (it rises at x = J1 - 3.0 .. J1 - 3.7 mm there).
    design, geo, solids, meshes = velo
    cl = constraint_layout(design, geo)
    s = cl.slot_mm / 2
    j1 = design.dimensions.palm_length_mm / 2
    block = f.prism(f.rect(j1 - 4.5, j1 - 2.5, 2.5, 4.4), cl.z_j1 - s - 0.05, cl.z_j1 + s + 0.05)
    meshes = dict(meshes, palm=check_solid("palm", solids["palm"] + block))
    with pytest.raises(StageError, match="constraint tendon: the free span along the proximal link runs through the palm"):
        check_constraint_line(design, geo, meshes)
