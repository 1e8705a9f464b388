"""Report section of the mandrel tuning kit (cadgen.geometry.mandrel_kit, from build.json): what
each alternative mandrel does to the finger by the model, and which one to fit for what."""

from __future__ import annotations

from .blocks import Block, Link


def mandrel_section(ctx) -> list[Block]:
    """The tuning kit's table and the advice drawn from it."""
    return kit_blocks(ctx.results["build"].mandrel_kit, Block)


def _advice(entries: list[dict]) -> list[str]:
    """One sentence per joint and symptom, from the entries that can be fitted."""
    out = []
    for joint in ("J1", "J2"):
        rows = [e for e in entries if e["joint"] == joint and e["effects"]]
        base = next((e for e in rows if e["optimized"]), None)
        # Only mandrels with which the finger still opens, closes parallel and envelops.
        rows = [e for e in rows if e["effects"]["passes"] or e is base]
        if base is None:
            continue
        name = "r1" if joint == "J1" else "r2"
        onset0, env0 = base["effects"]["closing_onset_n"], base["effects"]["envelop_onset_n"]
        later = [e for e in rows if onset0 is not None and (e["effects"]["closing_onset_n"] or 0) > onset0]
        earlier = [e for e in rows if onset0 is not None and e["effects"]["closing_onset_n"] is not None
                   and e["effects"]["closing_onset_n"] < onset0]
        softer = [e for e in rows if env0 is not None and e["effects"]["envelop_onset_n"] is not None
                  and e["effects"]["envelop_onset_n"] < env0]

        def nearest(cands):
            return min(cands, key=lambda e: abs(e["step_mm"])) if cands else None

        for wanted, cand, what, key in (("closes too early", nearest(later), "closing onset", "closing_onset_n"),
                                        ("closes too late", nearest(earlier), "closing onset", "closing_onset_n"),
                                        ("does not wrap an object", nearest(softer), "enveloping onset",
                                         "envelop_onset_n")):
            if cand is None:
                out.append(f"If the finger {wanted}: no {joint} mandrel of the kit changes the {what} that way"
                           " and keeps every behaviour condition.")
            else:
                out.append(f"If the finger {wanted}, fit the {joint} mandrel {name} = {cand['r_mm']:.2f} mm"
                           f" ({what} {base['effects'][key]:.2f} → {cand['effects'][key]:.2f} N, S"
                           f" {base['effects']['S']:.4g} → {cand['effects']['S']:.4g}).")
    return out


def kit_blocks(kit, block) -> list:
    """Blocks (made with ``block(kind, content)``) of the tuning kit ``kit`` (build.json's
    ``mandrel_kit``)."""
    if not kit:
        return []
    out = [block("h2", "Mandrel tuning kit"),
           block("p", "Each joint's mandrel is a printed puck in a pocket of its proximal body (the palm at J1, the"
                      " proximal link at J2), slid in from the body's outer face: with the tendons slackened it can"
                      " be pulled out and another fitted without reprinting a link. Besides the optimizer's choice"
                      " the kit offers r ± 0.5 and ± 1.0 mm; the figures are the kinetic model's for the finger"
                      " with that mandrel (the other joint keeps its own), onsets in N of tendon force. After"
                      " fitting another one, set `mandrels.fitted_r1_mm` / `fitted_r2_mm` in design.toml to its"
                      " radius and run `cadgen simulate design.toml`.")]
    advice = _advice(list(kit))
    if advice:
        out.append(block("ul", advice))
    rows = []
    for e in kit:
        eff = e["effects"] or {}
        m = eff.get("margins", {})
        note = ("optimizer's choice" if e["optimized"] else "") + (", fitted" if e["fitted"] else "")
        failing = [k for k, v in m.items() if v is not None and v <= 0]
        if eff and not eff.get("passes"):
            note += f", fails: {', '.join(failing)}"
        if e["excluded"]:
            note = f"left out: {e['excluded']}"
        rows.append([e["joint"], round(e["r_mm"], 3), f"{e['step_mm']:+g}",
                     Link(e["stl"], e["stl"].split("/")[-1]) if e["stl"] else "—",
                     eff.get("closing_onset_n"), eff.get("envelop_onset_n"), m.get("closes_parallel"),
                     m.get("envelops"), m.get("opens"), eff.get("S"), note.lstrip(", ")])
    out.append(block("table", (["joint", "r (mm)", "step (mm)", "STL", "closing onset (N)", "enveloping onset (N)",
                                "margin closes parallel", "margin envelops", "margin opens", "S", "note"], rows)))
    return out
