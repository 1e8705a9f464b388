"""The printed mandrels and their tuning kit: grooves measured on the written meshes, the kit's
left-out entries, the fit in the pocket and the assembly check's insertion path."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from cadgen.design import load_design
from cadgen.errors import StageError
from cadgen.geometry.asbuilt import as_built
from cadgen.geometry.assembly import narrowed_to_layout
from cadgen.geometry.constraint_cams import constraint_layout
from cadgen.geometry.validate import check_mandrel_keys
from cadgen.kinetics.cost import CostConfig, cost, design_lengths
from cadgen.simulate.quasistatic import simulate
from cadgen.geometry.mandrel import MANDREL_LIP_MM, flange_lip_mm, mandrel_layout, radius_limits
from cadgen.geometry.mandrel_kit import entry_problem
from cadgen.geometry.orient import choose, oriented
from cadgen.geometry.parts import geometry
from cadgen.parts import assemble

#: Shares conftest.py's velo_written build with tests/test_geometry_build.py (one worker computes it).
pytestmark = pytest.mark.xdist_group("velo_written")

ROOT = Path(__file__).resolve().parents[1]
VELO = ROOT / "templates" / "velo-paper.toml"


@pytest.fixture(scope="module")
def built(velo_written):
    """velo-paper assembled, gated and written without renders (conftest.py: shared with the
    rebuild test, on one worker)."""
    return velo_written


def _radii_at(mesh: trimesh.Trimesh, z: float) -> np.ndarray:
    """Distances from the mandrel's axis of every vertex of the mesh's section at height z."""
    section = mesh.section(plane_origin=(0.0, 0.0, z), plane_normal=(0.0, 0.0, 1.0))
    pts = np.asarray(section.vertices)[:, :2]
    return np.hypot(pts[:, 0], pts[:, 1])


def _seat_frame(asm, name: str, mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """The written (print-oriented) mesh moved back into the mandrel's joint frame: the written
    file is the solid turned and moved by its orientation (cadgen.geometry.orient), so undo it
    by matching the solid's own laid-flat vertices."""
    solid = next(p.solid for p in asm.printed if p.name == name)
    o = choose(solid)
    flat = np.asarray(oriented(solid, o).to_mesh().vert_properties)[:, :3]
    seat = np.asarray(solid.to_mesh().vert_properties)[:, :3]
    # The orientation is a rotation plus a translation: solve it from the vertex pairs.
    a = np.hstack([flat, np.ones((len(flat), 1))])
    m, *_ = np.linalg.lstsq(a, seat, rcond=None)
    back = np.hstack([np.asarray(mesh.vertices), np.ones((len(mesh.vertices), 1))]) @ m
    return trimesh.Trimesh(vertices=back, faces=mesh.faces, process=False)


def test_groove_radii_measured_on_the_written_meshes(built):
    design, asm, out, summary = built
    geo = geometry(design, asm.hardware)
    half_d = design.fabrication.tendon_diameter_mm / 2
    rc = design.mandrels.constraint_r_mm
    written = [(e["part"], e["r_mm"], out / e["stl"]) for e in summary["mandrel_kit"] if e["stl"]]
    written += [("mandrel_j1", design.mandrels.fitted_r1, out / "stl" / "mandrel_j1.stl"),
                ("mandrel_j2", design.mandrels.fitted_r2, out / "stl" / "mandrel_j2.stl")]
    assert len(written) >= 6
    for part, r, path in written:
        mesh = _seat_frame(asm, part, trimesh.load_mesh(path))
        # Flexor plane: the disc's edge is the groove bottom; the line's centre runs d/2 out.
        flexor = _radii_at(mesh, geo.lay.z_flexor)
        assert abs(flexor.max() + half_d - r) <= 0.05, (path.name, flexor.max() + half_d, r)
        # Auxiliary plane: the cam's outer arc (extensor, at r) and inner sector (constraint, at rc).
        aux = _radii_at(mesh, geo.lay.z_aux)
        assert abs(aux.min() + half_d - min(r, rc)) <= 0.05, (path.name, aux.min() + half_d)
        assert abs(aux.max() + half_d - max(r, rc)) <= 0.05, (path.name, aux.max() + half_d)


def test_report_table_radii_are_the_written_files(built):
    _design, _asm, out, summary = built
    for e in summary["mandrel_kit"]:
        if e["stl"]:
            assert (out / e["stl"]).is_file()
            assert f"r{e['r_mm']:.2f}" in e["stl"]
            assert e["effects"]["S"] > 0 and e["effects"]["closing_onset_n"] is not None
        else:
            assert e["excluded"] and "\n" not in e["excluded"]
    assert sum(e["optimized"] for e in summary["mandrel_kit"]) == 2


def test_kit_entry_breaking_the_flange_lip_is_left_out_with_its_reason():
    design = load_design(VELO)
    asm = assemble(design)
    geo = geometry(design, asm.hardware)
    ml = mandrel_layout(design, geo, "distal")
    # A radius whose line would stand above the knuckle-sized flanges, with the bounds widened so
    # that only the wall rule can refuse it.
    r = ml.flange_flat_r_mm - design.fabrication.tendon_diameter_mm / 2 - MANDREL_LIP_MM / 2
    wide = dataclasses.replace(design, bounds={"r2": (1.0, 10.0)})
    assert flange_lip_mm(ml, r) < MANDREL_LIP_MM
    reason = entry_problem(wide, asm.hardware, "distal", r)
    assert reason is not None and "lip" in reason and reason.startswith("r2 = ")
    # Outside the search bounds: refused for that.
    hi = 10.0
    assert "search bounds" in entry_problem(design, asm.hardware, "distal", hi)
    # The optimized radius itself is fine.
    assert entry_problem(design, asm.hardware, "distal", design.mandrels.r2_mm) is None


def test_assembly_check_covers_the_mandrels(built):
    _design, _asm, _out, summary = built
    ac = summary["assembly_check"]
    inserted = [p for p in ac["insertions"] if "mandrel" in p["what"]]
    assert {p["part"] for p in inserted} == {"palm", "proximal_link"}
    assert all(p["direction"] == [0.0, 0.0, 1.0] for p in inserted)
    assert ac["max_insertion_overlap_mm3"] < 1e-3
    fits = [f for f in ac["fits"] if f["part"] == "mandrel"]
    assert len(fits) == 2
    for fit in fits:
        assert fit["clearance_mm"] == pytest.approx(fit["intended_clearance_mm"], abs=0.01)
    assert all(v < 1e-3 for v in summary["mandrels_in_pockets_overlap_mm3"].values())


def test_fitted_mandrel_is_what_simulate_and_the_build_use():
    design = load_design(VELO)
    swapped = design.replace(mandrels=dataclasses.replace(design.mandrels, fitted_r1_mm=2.9))
    fitted = swapped.as_fitted()
    assert fitted.mandrels.r1_mm == 2.9 and fitted.mandrels.r2_mm == design.mandrels.r2_mm
    asm = assemble(swapped)
    j1 = next(p.solid for p in asm.printed if p.name == "mandrel_j1")
    geo = geometry(swapped, asm.hardware)
    poly = np.vstack([np.asarray(p) for p in j1.slice(geo.lay.z_flexor).to_polygons()])
    assert np.hypot(poly[:, 0], poly[:, 1]).max() + 0.25 == pytest.approx(2.9, abs=0.01)
    # the palm is the one built for r1 (unchanged by the swap)
    palm0 = next(p.solid for p in assemble(design).printed if p.name == "palm")
    assert next(p.solid for p in asm.printed if p.name == "palm").volume() == pytest.approx(palm0.volume())
    # design.toml round trip keeps the fitted radius
    text = swapped.to_toml()
    assert "fitted_r1_mm = 2.9" in text
    # a new kinetic vector with another r1 forgets the fitted mandrel
    x = swapped.kinetic_vector()
    x[14] = 2.0
    assert swapped.with_kinetic_vector(x).mandrels.fitted_r1 == 2.0
    assert json.loads(json.dumps(fitted.to_dict()))["mandrels"]["fitted_r1_mm"] == 2.9


def test_a_swapped_mandrel_is_what_simulate_and_the_as_built_line_use():
    design = load_design(VELO)
    r2 = round(design.mandrels.r2_mm - 0.5, 3)
    swapped = design.replace(mandrels=dataclasses.replace(design.mandrels, fitted_r2_mm=r2))
    rebuilt = design.replace(mandrels=dataclasses.replace(design.mandrels, r2_mm=r2))
    # cadgen simulate: the finger with the fitted mandrel is the design of that radius.
    a, b = simulate(swapped, steps=40), simulate(rebuilt, steps=40)
    assert a.to_json() == b.to_json()
    assert a.to_json() != simulate(design, steps=40).to_json()
    # The as-built line wraps the fitted puck and is compared with the fitted model.
    doc = as_built(swapped, assemble(swapped))
    assert doc["max_error_mm"]["J2"] <= design.fabrication.max_arm_error_mm
    assert doc["S"]["model"] == pytest.approx(float(cost(np.array(rebuilt.kinetic_vector()), design_lengths(rebuilt),
                                                         CostConfig.from_model(rebuilt.model))[0][0]), abs=1e-5)


def test_search_bounds_carry_the_mandrel_limits():
    design = load_design(VELO)
    asm = assemble(design)
    narrowed = narrowed_to_layout(design, asm.hardware)
    lo2, hi2 = dict(narrowed.bounds)["r2"]
    geo = geometry(design, asm.hardware)
    ml = mandrel_layout(design, geo, "distal")
    # the top of the layout's range is where the flanges keep exactly the lip; the search takes
    # the tighter of it and the template's bound
    limits = radius_limits(design, geo)
    assert flange_lip_mm(ml, limits["r2"][1]) == pytest.approx(MANDREL_LIP_MM)
    assert hi2 == pytest.approx(min(limits["r2"][1], 3.5)) and lo2 == pytest.approx(limits["r2"][0])
    # at the bottom of r2's range the key keeps the wall to both aux channels; below it, not
    walls = check_mandrel_keys(design.replace(mandrels=dataclasses.replace(design.mandrels, r2_mm=lo2)),
                               asm.hardware)
    assert min(walls.values()) >= design.fabrication.min_wall_mm - 1e-6
    with pytest.raises(StageError, match="J2 mandrel's key"):
        check_mandrel_keys(design.replace(mandrels=dataclasses.replace(design.mandrels, r2_mm=lo2 - 0.2)),
                           asm.hardware)


def test_constraint_cams_measured_on_the_written_meshes(built):
    # The constraint's J1 cam (the J1 puck's bottom flange, palm-fixed) and J2 cam (the cam plate
    # screwed to the distal link) at their planes: the cam's edge is rc - d/2 (the line's centre
    # runs at rc), the flange below the groove stands out to the knuckle's radius at least (past the
    # line's outer edge rc + d/2; the J1 key and the plate's strip reach farther).
    design, asm, out, summary = built
    geo = geometry(design, asm.hardware)
    cl = constraint_layout(design, geo)
    half_d = design.fabrication.tendon_diameter_mm / 2
    rc = design.mandrels.constraint_r_mm
    for part, z in (("mandrel_j1", cl.z_j1), ("constraint_cam_j2", cl.z_j2)):
        mesh = _seat_frame(asm, part, trimesh.load_mesh(out / "stl" / f"{part}.stl"))
        radii = _radii_at(mesh, z)
        assert abs(radii.min() + half_d - rc) <= 0.01, (part, radii.min() + half_d)
        flange = _radii_at(mesh, z - cl.slot_mm / 2 - 0.3)  # below the groove: the full flange
        assert flange.max() >= geo.lay.knuckle_r_mm - 0.01 > rc + half_d, part
    # As built, the line wraps both cams at every pose of the fingertip range: the held sum is
    # 90 deg and both arms are rc, on the palm at J1 and on the distal link at J2.
    c = summary["constraint"]
    assert c["wraps_everywhere"] and c["unresolved_poses"] == 0
    assert c["max_parallel_error_deg"] <= 1e-6 <= c["limit_deg"]
    assert c["arm_range_mm"] == {"J1": [rc, rc], "J2": [rc, rc]}
    assert {j: v["body"] for j, v in c["cams"].items()} == {"J1": "palm", "J2": "distal link"}
    assert c["line_check"]["poses"] == 21 and c["line_check"]["points_checked"] > 0
