"""Output folders that never lose what cadgen did not write, and output files checked up front.

Every command that fills a folder (``cadgen build``, ``gripper``, ``bom``, ``simulate``) goes
through :func:`open_out_dir`:

1. Before any long work, the folder is checked: a path that names a file, or a place that cannot
   be written, is refused in one line. A folder that holds files cadgen did not write is refused
   unless ``force`` is given; with ``force`` those files are kept, and a file of theirs that the
   command would overwrite is still refused. What cadgen wrote is listed, file by file with the
   command that wrote it, in the folder's :data:`MANIFEST`.
2. The command writes into a hidden staging folder (beside the target when its parent can be
   written, else inside it).
3. On success the staged files are moved into the target one by one (each ``os.replace`` is
   atomic, and SIGINT/SIGTERM are held back for those few milliseconds); files this command
   wrote last time and not this time are removed; then the manifest is rewritten. Nothing that
   the manifest does not list is ever replaced or removed.
4. On any error the staging folder and any folder created for the run are removed: nothing is
   written, nothing is deleted. A staging folder left by a SIGKILL is removed by the next run.

:func:`check_out_file` does step 1 for commands that write one file (a template, a PNG).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator

from . import atomic
from .errors import CadgenError

MANIFEST = "cadgen-manifest.json"
_STAGING_PREFIX = ".cadgen-partial-"
FORCE_HELP = ("Write into an --out folder that also holds files cadgen did not write; those are kept "
              f"(only the files cadgen wrote, listed in its {MANIFEST}, are ever replaced or removed).")


def out_help(what: str) -> str:
    """The --out help line of a folder-writing command: what it writes and the ownership rule."""
    return (f"Folder for {what}. Only files cadgen wrote there (listed in {MANIFEST}) are replaced; "
            "a non-empty folder holding anything else is refused unless --force.")


class OutDirError(CadgenError):
    """An output folder or file that cannot or must not be written."""

    def __init__(self, option: str, path: str | Path, problem: str):
        super().__init__(f"{option} = {str(path)!r}: {problem}")


def read_manifest(folder: Path) -> dict[str, str]:
    """{relative file path: command that wrote it} of a folder ({} if it has no manifest)."""
    try:
        data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        files = data["files"]
        if isinstance(files, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in files.items()):
            return files
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return {}


def pid_alive(pid: int | None) -> bool:
    """Whether a process with id ``pid`` exists (one of another user counts): a writer that
    left a staging folder or a results-database row behind may still be at work."""
    if not pid:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
    return True


def _is_staging(name: str) -> bool:
    return name.startswith(_STAGING_PREFIX)


def _remove_stale_staging(folder: Path, name: str) -> None:
    """Remove staging folders of ``name`` left in ``folder`` by runs that no longer exist."""
    try:
        entries = list(folder.iterdir())
    except OSError:
        return
    for entry in entries:
        if not entry.name.startswith(f"{_STAGING_PREFIX}{name}-"):
            continue
        parts = entry.name.rsplit("-", 2)  # prefix+name, pid, random suffix
        pid = parts[1] if len(parts) == 3 else ""
        if pid.isdigit() and int(pid) != os.getpid() and pid_alive(int(pid)):
            continue
        shutil.rmtree(entry, ignore_errors=True)


def _iter_files(folder: Path) -> Iterator[str]:
    """Every file (and symlink) below ``folder`` as a relative path, in sorted order, skipping
    cadgen's own manifest and staging folders. Lazy, so a check can stop at the first hit."""
    for root, dirs, files in os.walk(folder):
        rel_root = Path(root).relative_to(folder)
        top = rel_root == Path(".")
        if top:
            dirs[:] = [d for d in dirs if not _is_staging(d)]
            files = [f for f in files if f != MANIFEST]
        links = [d for d in dirs if (Path(root) / d).is_symlink()]
        dirs[:] = sorted(d for d in dirs if d not in links)
        for name in sorted([*files, *links]):
            yield name if top else str(rel_root / name)


def _files_under(folder: Path) -> list[str]:
    return sorted(_iter_files(folder))


def _created_dirs(path: Path) -> list[Path]:
    """The folders ``mkdir(parents=True)`` of ``path`` would create, deepest first."""
    missing = []
    p = path
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    return missing


def _remove_if_empty(dirs: list[Path]) -> None:
    for d in dirs:
        try:
            d.rmdir()
        except OSError:
            break


class OutDir:
    """One command's run into one output folder: check, stage, then commit or roll back."""

    def __init__(self, path: str | Path, *, command: str, claims: Iterable[str] = (), force: bool = False,
                 option: str = "--out"):
        if str(path).strip() == "":
            raise OutDirError(option, path, "must name a folder")
        self.given = str(path)
        self.target = Path(os.path.abspath(path))
        self.command = command
        self.option = option
        self.claims = tuple(claims)
        if self.target.exists() and not self.target.is_dir():
            raise OutDirError(option, path, "is a file, not a folder; name a new or empty folder")
        self.manifest = read_manifest(self.target) if self.target.is_dir() else {}
        self._check_contents(force)
        self.created = _created_dirs(self.target)
        try:
            self.target.mkdir(parents=True, exist_ok=True)
            parent_ok = os.access(self.target.parent, os.W_OK | os.X_OK) and self.target.parent != self.target
            home = self.target.parent if parent_ok else self.target
            _remove_stale_staging(home, self.target.name)
            self.staging = Path(tempfile.mkdtemp(prefix=f"{_STAGING_PREFIX}{self.target.name}-{os.getpid()}-",
                                                 dir=home))
            self.staging.chmod(0o755)
            probe = self.target / f"{_STAGING_PREFIX}probe-{os.getpid()}"
            probe.write_bytes(b"")
            probe.unlink()
        except OSError as exc:
            self._cleanup()
            raise OutDirError(option, path, f"cannot write there ({exc.strerror or exc})") from None

    def _check_contents(self, force: bool) -> None:
        """Refuse a folder holding files cadgen did not write (unless ``force``), and, with
        ``force``, one whose foreign files carry a name this command writes. Stops at the first
        such file, so a large folder (``--out ~``) is not walked to its end."""
        if not self.target.is_dir():
            return
        try:
            if not force:
                first = next((f for f in _iter_files(self.target) if f not in self.manifest), None)
                if first is not None:
                    legacy = (not self.manifest and (self.target / "cache").is_dir()
                              and ((self.target / "design.json").is_file() or (self.target / "build.json").is_file()))
                    hint = ("; it looks like the output of a cadgen older than its manifests: remove it and run "
                            "again" if legacy else "")
                    raise OutDirError(self.option, self.given,
                                      f"holds files cadgen did not write (e.g. {first!r}); name a new or empty "
                                      f"folder, or pass --force to write beside them (they are kept){hint}")
                return
            for claim in self.claims:
                path = self.target / claim
                names = ([claim] if path.is_file() or path.is_symlink() else
                         [f"{claim}/{f}" for f in _iter_files(path)] if path.is_dir() else [])
                clash = next((f for f in names if f not in self.manifest), None)
                if clash is not None:
                    raise OutDirError(self.option, self.given,
                                      f"{clash!r} was not written by cadgen and `cadgen {self.command}` writes "
                                      "that name; move it or name another folder (nothing is overwritten, even "
                                      "with --force)")
        except OSError as exc:
            raise OutDirError(self.option, self.given, f"cannot read the folder ({exc.strerror or exc})") from None

    # ---- commit / roll back ------------------------------------------------------------------
    def commit(self) -> list[str]:
        """Move the staged files into the target, drop this command's stale files, rewrite the
        manifest. Returns the files written (relative paths)."""
        new = _files_under(self.staging)
        clash = [f for f in new if f not in self.manifest and (self.target / f).exists()]
        if clash:
            raise OutDirError(self.option, self.given,
                              f"{clash[0]!r} was not written by cadgen and would be overwritten; nothing was "
                              "written: move it or name another folder")
        blocked = _hold_signals()
        try:
            for rel in new:
                dst = self.target / rel
                dst.parent.mkdir(parents=True, exist_ok=True)
                if dst.is_dir() and not dst.is_symlink():
                    shutil.rmtree(dst)  # a folder of this name that cadgen owned, now a file
                _move(self.staging / rel, dst)
            keep = {f: c for f, c in self.manifest.items() if c != self.command and f not in new}
            for rel, cmd in self.manifest.items():
                if cmd == self.command and rel not in new:
                    stale = self.target / rel
                    if stale.is_file() or stale.is_symlink():
                        stale.unlink()
                    _prune_empty_parents(stale.parent, self.target)
            keep.update({f: self.command for f in new})
            atomic.write_text(self.target / MANIFEST,
                              json.dumps({"files": dict(sorted(keep.items()))}, indent=1) + "\n")
        finally:
            shutil.rmtree(self.staging, ignore_errors=True)
            _release_signals(blocked)
        return new

    def _cleanup(self) -> None:
        staging = getattr(self, "staging", None)
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        _remove_if_empty(self.created)

    def rollback(self) -> None:
        """Remove the staging folder and any folder created for this run (if still empty)."""
        self._cleanup()


def _move(src: Path, dst: Path) -> None:
    try:
        os.replace(src, dst)
    except OSError:  # another file system (the target is a mount point)
        shutil.copy2(src, dst.with_name(f".{dst.name}.tmp"))
        os.replace(dst.with_name(f".{dst.name}.tmp"), dst)


def _prune_empty_parents(folder: Path, stop: Path) -> None:
    while folder != stop and stop in folder.parents:
        try:
            folder.rmdir()
        except OSError:
            return
        folder = folder.parent


def _hold_signals():
    if not hasattr(signal, "pthread_sigmask"):
        return None
    return signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})


def _release_signals(previous) -> None:
    if previous is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


@contextmanager
def open_out_dir(path: str | Path, *, command: str, claims: Iterable[str] = (), force: bool = False,
                 option: str = "--out") -> Iterator[OutDir]:
    """Check ``path`` now (see the module docstring), yield the :class:`OutDir` whose ``staging``
    folder the command writes into, and commit when the block ends without error."""
    out = OutDir(path, command=command, claims=claims, force=force, option=option)
    try:
        yield out
    except BaseException:
        out.rollback()
        raise
    try:
        out.commit()
    except BaseException:
        out.rollback()
        raise


def check_out_file(path: str | Path, *, option: str = "--out", not_same_as: Iterable[str | Path] = ()) -> Path:
    """Check, before any long work, that the single file ``path`` can be written: not a folder,
    not one of the inputs (``not_same_as``), and its folder creatable and writable. Creates
    nothing that stays: any folder made for the probe is removed again."""
    if str(path).strip() == "":
        raise OutDirError(option, path, "must name a file")
    target = Path(os.path.abspath(path))
    if target.is_dir():
        raise OutDirError(option, path, "is a folder; name a file")
    for other in not_same_as:
        if Path(other).exists() and target.exists() and os.path.samefile(other, target):
            raise OutDirError(option, path, "is the input template; name a new file so the input is kept")
    created = _created_dirs(target.parent)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".probe", dir=target.parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutDirError(option, path, f"cannot write there ({exc.strerror or exc})") from None
    finally:
        _remove_if_empty(created)
    return target
