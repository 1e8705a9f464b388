"""The verdicts that decide whether a design works, from the stage records.

Five checks, each judged twice: by the kinetic model's behaviour margins (snap stage, the
design with catalog springs; a margin > 0 passes) and by the quasi-static closing simulation
(simulate stage). A check passes when both agree; a caution is a pass with something a builder
should know (a jump onto an object). The object set's force margin is judged the same way: by
the model's ``envelops_set`` margin on the set's contact poses and by the simulation's closings
on the set's objects at (1 - margin) x f_envel. A later check, such as a dynamic (MuJoCo) simulation,
appears as its own row: its stage record either has a ``verdict()`` method returning a
:class:`Verdict`, or a ``passes`` key in its JSON.

Every figure here is read from the records (design.json shows the same numbers) or from the
final design (design.toml).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..design import Design

#: The row of the dynamic check, whether or not it ran (its stage is named "verify").
VERIFY_CHECK = "Dynamic check (MuJoCo)"


@dataclass(frozen=True)
class Verdict:
    check: str
    status: str  # pass, fail, caution, not run
    model: str  # evidence from the kinetic model
    simulation: str  # evidence from the simulation
    caution: str = ""  # for a caution: what a builder should know, in a few words


def deg(x: float, digits: int = 1) -> str:
    """An angle (deg) with ``digits`` decimals, never '-0.0'."""
    text = f"{x:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def _object_name(spec: str) -> str:
    shape, _, size = spec.partition(":")
    return f"{size} mm {shape}" if shape == "circle" else spec


def _status(ok: bool, caution: bool = False) -> str:
    return "fail" if not ok else "caution" if caution else "pass"


def _margin(b: dict, name: str) -> str:
    return f"margin {b['behaviour'][name]['margin']:+.3f}"


def object_jumps(sim) -> list[dict]:
    """Closing snaps of the object runs: where the distal joint jumps onto the object, with the
    force and its margin to the top of the ramp (f_envel)."""
    out = []
    for label, run in sim.runs.items():
        if not run["object"]:
            continue
        for e in run["events"]:
            if e["kind"] == "snap" and e["note"].startswith("closing"):
                f, top = e["force_n"], run["f_max_n"]
                out.append({"run": label, "object": run["object"], "force_n": f, "f_envel_n": top,
                            "margin_n": top - f, "margin_pct": 100.0 * (top - f) / top,
                            "theta2_from_deg": e["theta_from_deg"][1], "theta2_to_deg": e["theta_to_deg"][1]})
    return out


def _opens(design: Design, b: dict, sim) -> Verdict:
    c = sim.checks
    rest = sim.runs["free"]["theta_released_deg"]
    ok = b["behaviour"]["opens"]["passed"] and c["returns_open"] and c["opens_under_hold"]
    again = c["open_again_n"]
    return Verdict(
        "Opens", _status(ok),
        f"{_margin(b, 'opens')}: the springs open the finger from every pose of the stroke while the motor "
        f"still holds {design.behaviour.open_force_n:g} N",
        (f"every run ends back at the open pose (θ1 = {deg(rest[0])}°, θ2 = {deg(rest[1])}°); released, the free "
         f"finger is open again from {again:.2f} N down" if again is not None else
         "the free finger does not end at its open pose"))


def _closes(design: Design, b: dict, sim) -> Verdict:
    c = sim.checks
    free = sim.runs["free"]
    st = free["stroke"]
    lo, hi = design.model.close_window
    f = design.model.f_close_n
    ok = b["behaviour"]["closes_parallel"]["passed"] and c["parallel_ok"]
    model = (f"{_margin(b, 'closes_parallel')} over closing forces {lo * f:.2f}–{hi * f:.2f} N "
             f"({lo:g}–{hi:g} × f_close): the four-bar closes and the passive tendon stays taut")
    if st["parallel_n"] is None:
        return Verdict("Closes parallel", "fail", model, "the free finger never leaves its open stop")
    a, z = st["parallel_n"]
    t0, t1 = st["parallel_theta1_deg"]
    text = (f"free closing stays parallel within {c['parallel_error_deg']:.2f}° (limit {c['parallel_tol_deg']:g}°) "
            f"from {a:.2f} to {z:.2f} N (θ1 {t0:.0f}° → {t1:.0f}°)")
    if st["straight_stop_n"] is not None:
        text += f"; at {st['straight_stop_n']:.2f} N the distal joint reaches its straight stop (θ1 = 90°)"
    if st["leaning_n"] is not None:
        text += (f"; from {st['leaning_n']:.2f} N the straight fingers lean inwards (the passive tendon "
                 f"slackens)")
    if st["fingers_meet_n"] is not None:
        text += (f"; the fingertips meet at {st['fingers_meet_n']:.2f} N and lean in "
                 f"{deg(st['lean_at_peak_deg'])}° at {free['f_max_n']:g} N (θ1 = {deg(free['theta_final_deg'][0])}°, "
                 f"θ2 = {deg(free['theta_final_deg'][1])}°): the gripper is shut")
    return Verdict("Closes parallel", _status(ok), model, text)


def _releases(b: dict, sim) -> Verdict:
    c = sim.checks
    err = sim.runs["free"]["stroke"]["release_parallel_error_deg"]
    ok = b["behaviour"]["releases_parallel"]["passed"] and (err is None or err <= c["parallel_tol_deg"])
    text = ("letting go, the free finger " + ("stays parallel within " f"{err:.2f}°" if err is not None
                                                else "has no parallel stretch")
            + (f" and is open again from {c['open_again_n']:.2f} N down" if c["open_again_n"] is not None else ""))
    return Verdict("Releases parallel", _status(ok),
                   f"{_margin(b, 'releases_parallel')}: while the motor lets go, the distal joint stays on the "
                   "passive tendon", text)


def _envelops(design: Design, b: dict, sim) -> Verdict:
    runs = [(run["object"], run["outcome"], run["outcome_note"]) for run in sim.runs.values() if run["object"]]
    ok = b["behaviour"]["envelops"]["passed"] and all(o == "enveloping" for _, o, _ in runs)
    onset = b["envelop_onset_n"]
    model = (f"{_margin(b, 'envelops')}: with its proximal link blocked (θ1 ≥ 45°) the finger flexes its distal "
             f"joint at f_envel = {design.model.f_envel_n:g} N"
             + (f"; every blocked pose flexes above {onset:.2f} N" if onset is not None else ""))
    sim_text = "; ".join(f"{_object_name(obj)}: {outcome} ({note})" for obj, outcome, note in runs)
    return Verdict("Envelops", _status(ok), model, sim_text or "no object was simulated")


def _no_snap(b: dict, sim) -> Verdict:
    free_snaps = [e for e in sim.runs["free"]["events"] if e["kind"] == "snap" and e["note"].startswith("closing")]
    jumps = object_jumps(sim)
    ok = b["behaviour"]["no_snap"]["passed"] and not free_snaps
    onset = b["closing_onset_n"]
    model = (f"{_margin(b, 'no_snap')}: the force that holds a parallel pose rises over the whole stroke"
             + (f" (closing starts at {onset:.2f} N)" if onset is not None else ""))
    parts = ["free closing: no jump" if not free_snaps else
             "free closing jumps " + ", ".join(f"at {e['force_n']:.2f} N" for e in free_snaps)]
    for j in jumps:
        parts.append(f"onto the {_object_name(j['object'])} θ2 jumps {j['theta2_from_deg']:.0f}° → "
                     f"{j['theta2_to_deg']:.0f}° at {j['force_n']:.2f} N, {j['margin_n']:.2f} N "
                     f"({j['margin_pct']:.1f} %) below f_envel = {j['f_envel_n']:g} N")
    caution = ""
    if jumps:
        worst = max(jumps, key=lambda j: j["force_n"])
        parts.append(f"below {worst['force_n']:.2f} N the {_object_name(worst['object'])} is held by the "
                     "proximal links alone; a motor that cannot reach f_envel may never close the distal links on it")
        caution = (f"the distal links jump onto the {_object_name(worst['object'])} at {worst['force_n']:.2f} N, "
                   f"only {worst['margin_pct']:.1f} % below f_envel = {worst['f_envel_n']:g} N")
    return Verdict("No snap-through", _status(ok, caution=bool(jumps)), model, "; ".join(parts), caution)


def verify_verdict(record) -> Verdict:
    """The dynamic check's row: its own verdict when its stage ran, else 'not run'."""
    if record is None:
        return Verdict(VERIFY_CHECK, "not run", "—",
                       "not part of this run (the verify stage writes verify.json)")
    verdict = getattr(record, "verdict", None)
    if callable(verdict):
        return verdict()
    data = record.to_json()
    data = data.get("document", data)  # the verify stage keeps verify.json's object as its document
    passed = data.get("passes")
    status = "pass" if passed is True else "fail" if passed is False else "not run"
    return Verdict(VERIFY_CHECK, status, "—", str(data.get("summary") or _verify_summary(data)))


def _verify_summary(data: dict) -> str:
    """One sentence from verify.json: MuJoCo's free-closing figures beside the quasi-static model's,
    and each target with its outcome."""
    free = data.get("runs", {}).get("free", {})
    mj, qs = free.get("mujoco", {}), free.get("quasistatic", {})
    parts = []
    if mj:
        parts.append(f"MuJoCo closes at {mj.get('closing_onset_n')} N (quasi-static {qs.get('closing_onset_n')} N), "
                     f"parallel within {mj.get('parallel_error_deg')}°")
    for name, t in sorted(data.get("targets", {}).items()):
        parts.append(f"{name.replace('_', ' ')}: {'met' if t.get('ok') else 'NOT met'}")
    return "; ".join(parts) or "see verify.json"


#: The row of the object set's force-margin check.
SET_CHECK = "Envelops the set with the force margin"


def set_verdict(design: Design, b: dict, sim) -> Verdict:
    """The object set's check: the smallest and largest enveloped objects, closed on at the middle
    of their depth bands by the simulation with only (1 - margin) x f_envel."""
    checks = sim.set_checks
    margin, force = checks["envelop_force_margin"], checks["f_max_n"]
    es = b.get("envelops_set")
    if es is None:
        model = (f"{_margin(b, 'envelops')}: the design lists no contact poses of the set; the enveloping "
                 f"condition is held at (1 − {margin:g}) × f_envel = {force:g} N on the model's poses only")
        model_ok = True
    else:
        onset = "never" if es["onset_n"] is None else f"{es['onset_n']:.2f} N"
        model = (f"margin {es['margin']:+.3f} at (1 − {margin:g}) × f_envel = {force:g} N along the distal's flex "
                 f"to the contacts of {es['poses']} contact poses of the set ({es['points']} points); "
                 f"the distal flexes onto every one above {onset}")
        if es.get("held_poses"):
            model += (f"; at {es['held_poses']} of them the grasp holds there and at f_envel "
                      f"(τ1 ≥ (m1/m2) τ2: the proximal link stays on the object)")
        model_ok = es["passed"]
    if not checks["runs"]:
        return Verdict(SET_CHECK, "not run", model, "no object of the set is enveloped")
    text = "; ".join(f"{r['name']} at {r['depth_mm']:.1f} mm depth: {r['outcome']}" for r in checks["runs"])
    return Verdict(SET_CHECK, _status(model_ok and checks["all_envelop"]), model, f"at {force:g} N: {text}")


#: The row of the built constraint tendon's coupling (build stage).
CONSTRAINT_CHECK = "Constraint tendon as built"


def constraint_verdict(build, tol_deg: float) -> Verdict:
    """Whether the constraint tendon, as routed in the parts, holds theta1 + theta2 = 90 deg over the
    fingertip range within ``tol_deg`` (:mod:`cadgen.geometry.constraint_path`)."""
    c = getattr(build, "constraint", None) if build is not None else None
    if not c:
        return Verdict(CONSTRAINT_CHECK, "not run", "—", "not part of this run (the build stage computes it)")
    model = "the model takes the passive tendon as θ1 + θ2 ≥ 90° (equal mandrels wrapped at both joints)"
    err = c["max_parallel_error_deg"]
    if err is None:
        return Verdict(CONSTRAINT_CHECK, "fail", model, "the routed line is never taut again after the open pose")
    lo, hi = c["held_sum_deg"]
    tol_deg = c.get("limit_deg", tol_deg)  # the gate's fabrication.max_constraint_error_deg
    a1, a2 = c["arm_range_mm"]["J1"], c["arm_range_mm"]["J2"]
    wraps = "wraps both cams everywhere" if c["wraps_everywhere"] else "leaves its cams at some poses"
    text = (f"as routed in the parts the line {wraps}: its arm is {a1[0]:.2f}–{a1[1]:.2f} mm at J1 and "
            f"{a2[0]:.2f}–{a2[1]:.2f} mm at J2 (rc = {c['rc_mm']:g} mm), so, cut taut at the open pose, it holds "
            f"θ1 + θ2 between {lo:.1f}° and {hi:.1f}° over the fingertip range: the distal links leave parallel "
            f"by up to {err:.1f}° where the constraint carries the grasp (limit {tol_deg:g}°)")
    return Verdict(CONSTRAINT_CHECK, _status(err <= tol_deg), model, text)


def verdicts(design: Design, results: dict) -> list[Verdict]:
    """The five behaviour checks, the object set's force margin, the built constraint tendon, then
    the dynamic check."""
    b = results["snap"].behaviour_after
    sim = results["simulate"]
    return [_opens(design, b, sim), _closes(design, b, sim), _releases(b, sim), _envelops(design, b, sim),
            _no_snap(b, sim), set_verdict(design, b, sim),
            constraint_verdict(results.get("build"), sim.checks["parallel_tol_deg"]),
            verify_verdict(results.get("verify"))]


def headline(rows: list[Verdict]) -> tuple[bool, str]:
    """(works, one sentence): the report's first line."""
    ran = [r for r in rows if r.status != "not run"]
    failed = [r.check for r in ran if r.status == "fail"]
    cautions = [r.caution or r.check for r in ran if r.status == "caution"]
    skipped = [r.check for r in rows if r.status == "not run"]
    if failed:
        text = (f"Verdict: this design does NOT work as intended: {', '.join(failed)} "
                f"{'fails' if len(failed) == 1 else 'fail'} ({len(ran) - len(failed)} of {len(ran)} checks pass).")
    else:
        text = (f"Verdict: the design works. All {len(ran)} checks pass in the kinetic model and in the "
                "closing simulation.")
    if cautions:
        text += f" Caution: {'; '.join(cautions)} (see the table)."
    if skipped:
        text += f" Not run: {', '.join(skipped)}."
    return not failed, text
