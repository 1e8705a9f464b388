"""Slice the written parts with PrusaSlicer's command line (an optional tool) and read the G-code's
estimates: print time and filament per part and for the whole plate.

The slicer is ``prusa-slicer`` on PATH (or the file named by the environment variable
CADGEN_SLICER). Parts whose orientation needs no supports (:mod:`cadgen.geometry.orient`) are
sliced with supports off, the others with automatic supports; the plate with supports if any part
needs them. Everything else is PrusaSlicer's default profile.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from ..errors import StageError

#: Longest a single slicing may take (s).
SLICE_TIMEOUT_S = 600


def find_slicer() -> str | None:
    """Path of the slicer's executable, or None."""
    env = os.environ.get("CADGEN_SLICER")
    if env:
        return env if Path(env).exists() else None
    return shutil.which("prusa-slicer")


def parse_gcode(text: str) -> dict:
    """Print time (s) and filament (mm, cm3) from the comments PrusaSlicer writes into its G-code."""
    out = {}
    m = re.search(r"^; estimated printing time \(normal mode\) = (.+)$", text, re.M)
    if m:
        out["print_time_s"] = _seconds(m.group(1))
        out["print_time"] = m.group(1).strip()
    m = re.search(r"^; filament used \[mm\] = ([0-9.]+)", text, re.M)
    if m:
        out["filament_mm"] = float(m.group(1))
    m = re.search(r"^; filament used \[cm3\] = ([0-9.]+)", text, re.M)
    if m:
        out["filament_cm3"] = float(m.group(1))
    return out


def _seconds(text: str) -> int:
    total = 0
    for value, unit in re.findall(r"(\d+)\s*([dhms])", text):
        total += int(value) * {"d": 86400, "h": 3600, "m": 60, "s": 1}[unit]
    return total


def slice_file(slicer: str, model: Path, *, supports: bool) -> dict:
    """Slice one STL or 3MF; the G-code's estimates (raises StageError if the slicer fails)."""
    with tempfile.TemporaryDirectory(prefix="cadgen-slice-") as tmp:
        gcode = Path(tmp) / (model.stem + ".gcode")
        cmd = [slicer, "--export-gcode", "--output", str(gcode)]
        cmd += ["--support-material", "--support-material-auto"] if supports else ["--support-material=0"]
        cmd.append(str(model))
        try:
            res = subprocess.run(cmd, capture_output=True, text=True, timeout=SLICE_TIMEOUT_S, check=False)
        except subprocess.TimeoutExpired:
            raise StageError("build", f"slicer: {model.name} took longer than {SLICE_TIMEOUT_S} s") from None
        if res.returncode != 0 or not gcode.exists():
            last = (res.stderr or res.stdout).strip().splitlines()[-1:] or ["no output"]
            raise StageError("build", f"slicer: {model.name} failed (exit {res.returncode}): {last[0]}")
        est = parse_gcode(gcode.read_text(errors="replace"))
    return {"supports": supports, **est}


def slice_build(folder: Path, print_info: dict[str, dict], plate: str = "plate.3mf") -> dict:
    """Slice every part's STL and the plate in ``folder``; {"available": False, ...} without a slicer."""
    slicer = find_slicer()
    if slicer is None:
        return {"available": False, "reason": "prusa-slicer not found on PATH (set CADGEN_SLICER to use"
                                              " another path); parts were not sliced"}
    parts = {}
    for name, info in sorted(print_info.items()):
        parts[name] = slice_file(slicer, folder / info["stl"], supports=bool(info["supports_needed"]))
    need = any(bool(i["supports_needed"]) for i in print_info.values())
    return {"available": True, "slicer": Path(slicer).name, "parts": parts,
            "plate": slice_file(slicer, folder / plate, supports=need)}
