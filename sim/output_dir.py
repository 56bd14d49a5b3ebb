"""Output directories that never cost a user their data: checked before any work (an existing file, a
directory that is not empty, a place that cannot be written are refused), replaced only when the user says so
and only when this tool wrote them (a marker file inside says it did), and published whole (written under a
temporary name, renamed into place)."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

JSON_KEY = "written_by"
"""The key of every JSON file this tool writes as an output (value ``alter-sim``): only such a file may be
replaced (``--overwrite``)."""
MARKER = ".alter-sim-output"
"""The file in every directory this tool writes; only such a directory may be replaced (``--overwrite``)."""


class OutputError(ValueError):
    """An output path that cannot or may not be written; the message names the option and the path."""


def is_ours(path: Path) -> bool:
    """Whether ``path`` is a directory this tool wrote (it holds the marker)."""
    return (Path(path) / MARKER).is_file()


def _nearest_existing(path: Path) -> Path:
    p = path.absolute()
    while not (p.exists() or p.is_symlink()):  # a dangling or looping link stops the walk (and is refused)
        p = p.parent
    return p


def _check_writable(path: Path, flag: str) -> None:
    """Create and remove a probe directory where ``path`` will be made; raise OutputError if that fails."""
    base = _nearest_existing(path.absolute().parent)
    if not base.is_dir():
        raise OutputError(f"{flag} {path}: {base} is not a directory")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".alter-sim-probe-", dir=base))
    except OSError as exc:
        raise OutputError(f"{flag} {path}: cannot write in {base} ({exc.strerror or exc})") from None


def _contains_cwd(path: Path) -> bool:
    cwd, p = Path.cwd().resolve(), path.resolve()
    return p == cwd or p in cwd.parents


def check_output_dir(path: Path, overwrite: bool = False, flag: str = "--out", resume: bool = False,
                     resumable: bool = False) -> None:
    """Refuse, before any work, an output directory that is a file, a non-empty directory (unless
    ``overwrite`` and this tool wrote it, or ``resume`` and this tool wrote it), the working directory or
    one above it, or one in a place that cannot be written. ``resumable``: the refusal names --resume too."""
    path = Path(path)
    try:
        exists, is_dir, is_link = path.exists(), path.is_dir(), path.is_symlink()
    except OSError as exc:  # e.g. a name too long for the file system
        raise OutputError(f"{flag} {str(path)[:160]}: unusable path ({exc.strerror or exc})") from None
    if is_link:
        raise OutputError(f"{flag} {path}: is a symbolic link; name the directory itself")
    if exists and not is_dir:
        raise OutputError(f"{flag} {path}: exists and is not a directory")
    if exists and _contains_cwd(path):
        raise OutputError(f"{flag} {path}: is the working directory or one above it; name a new directory")
    if exists and any(path.iterdir()):
        allowed = "--overwrite" + (" or --resume" if resume or resumable else "")
        if not (overwrite or resume):
            raise OutputError(f"{flag} {path}: exists and is not empty; pass {allowed} to use it, or name a new "
                              f"directory")
        if not is_ours(path):
            raise OutputError(f"{flag} {path}: exists and was not written by alter-sim (no {MARKER} in it): "
                              f"refusing to touch it even with {allowed} (an output of an alter-sim before "
                              f"2026-12-16 has none: delete it yourself)")
        _refuse_foreign(path, flag)
    _check_writable(path, flag)


def check_output_file(path: Path, overwrite: bool = False, flag: str = "--json") -> None:
    """Refuse, before any work, an output file that exists (unless ``overwrite``), is a directory, or lies
    where nothing can be written."""
    path = Path(path)
    try:
        exists, is_file, is_link = path.exists(), path.is_file(), path.is_symlink()
    except OSError as exc:
        raise OutputError(f"{flag} {str(path)[:160]}: unusable path ({exc.strerror or exc})") from None
    if is_link:
        raise OutputError(f"{flag} {path}: is a symbolic link; name the file itself")
    if exists and not is_file:
        raise OutputError(f"{flag} {path}: exists and is not a file")
    if exists and not overwrite:
        raise OutputError(f"{flag} {path}: exists; pass --overwrite to replace it, or name a new file")
    if exists:
        ours, sign = _ownership(path)
        if not ours(path):
            raise OutputError(f"{flag} {path}: exists and was not written by alter-sim (no {sign} in it): refusing "
                              f"to replace it even with --overwrite")
    _check_writable(path, flag)


def _ownership(path: Path) -> tuple:
    """How to tell that this tool wrote the file ``path`` (by its kind), and the sign it looks for."""
    kind = path.suffix.lower()
    if kind == ".png":
        return is_our_png, f'"{PNG_SOFTWARE}" tag'
    if kind in (".yaml", ".yml"):
        return is_our_yaml, f"'{YAML_HEADER}' first line"
    if kind == ".rrd":
        return is_our_rrd, f"'{RRD_APP}' recording"
    return is_our_json, f'"{JSON_KEY}": "alter-sim"'


RRD_APP = "alter_sim"
"""The application id of the Rerun recordings this tool writes (its store info opens the file, uncompressed)."""


def is_our_rrd(path: Path) -> bool:
    """Whether ``path`` is a Rerun recording this tool wrote (an RRD file whose store info names RRD_APP)."""
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        return False
    return head.startswith(b"RRF2") and RRD_APP.encode() in head


def is_our_json(path: Path) -> bool:
    """Whether ``path`` is a JSON file this tool wrote (an object whose ``written_by`` is alter-sim)."""
    try:
        if path.stat().st_size > 64 * 2**20:
            return False
        doc = json.loads(path.read_bytes())
    except (OSError, ValueError, RecursionError):
        return False
    return isinstance(doc, dict) and doc.get(JSON_KEY) == "alter-sim"


PNG_SOFTWARE = "Software: alter-sim"
"""The text chunk of every PNG this tool writes as a named output file (``savefig(metadata=PNG_METADATA)``)."""
PNG_METADATA = {"Software": "alter-sim"}


def is_our_png(path: Path) -> bool:
    """Whether ``path`` is a PNG this tool wrote (its text chunk says Software: alter-sim)."""
    try:
        with open(path, "rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return False
    return head.startswith(b"\x89PNG") and b"tEXtSoftware\x00alter-sim" in head


YAML_HEADER = "# written by alter-sim"
"""The first line of every YAML file this tool writes as a named output file."""


def is_our_yaml(path: Path) -> bool:
    """Whether ``path`` is a YAML file this tool wrote (its first line starts with YAML_HEADER)."""
    try:
        with open(path, "rb") as f:
            return f.read(len(YAML_HEADER)) == YAML_HEADER.encode()
    except OSError:
        return False


def json_output(doc: dict) -> str:
    """``doc`` as the JSON text of an output file, with the key that lets ``--overwrite`` replace it."""
    return json.dumps({JSON_KEY: "alter-sim", **doc}, indent=2) + "\n"


def mark(path: Path) -> None:
    """Mark ``path`` as written by this tool, listing every file in it now: ``--overwrite`` may replace it
    later only while it holds nothing else (``foreign_files``)."""
    path = Path(path)
    files = sorted(f.relative_to(path).as_posix() for f in path.rglob("*")
                   if (f.is_file() or f.is_symlink()) and f != path / MARKER)
    (path / MARKER).write_text(f"{_HEADER}\nfiles:\n" + "".join(f"{f}\n" for f in files))


_HEADER = "written by alter-sim; 'alter-sim ... --overwrite' may replace this directory while it holds only these"


def _listed(path: Path) -> set[str]:
    """The files the marker of ``path`` lists (relative, POSIX); empty for a marker without a list."""
    lines = (path / MARKER).read_text(errors="replace").splitlines()
    return set(lines[lines.index("files:") + 1:]) if "files:" in lines else set()


def foreign_files(path: Path) -> list[str]:
    """Files under a marked ``path`` that no marker lists (the user's, added since): relative, sorted. A
    marked subdirectory (a run inside a tables or gate directory) answers for its own files."""
    path = Path(path)
    listed, found = _listed(path), []
    for dirpath, dirnames, filenames in os.walk(path):
        d = Path(dirpath)
        if d != path and is_ours(d):
            found += [f"{d.relative_to(path).as_posix()}/{f}" for f in foreign_files(d)]
            dirnames.clear()
            continue
        for name in filenames:
            rel = (d / name).relative_to(path).as_posix()
            if rel != MARKER and rel not in listed:
                found.append(rel)
    return sorted(found)


def _refuse_foreign(path: Path, flag: str) -> None:
    extra = foreign_files(path)
    if extra:
        shown = ", ".join(extra[:3]) + (f" and {len(extra) - 3} more" if len(extra) > 3 else "")
        raise OutputError(f"{flag} {path}: alter-sim wrote it, but it now also holds files it did not write "
                          f"({shown}); move them out or name a new directory")


def fresh_dir(path: Path) -> Path:
    """An empty, marked directory at ``path`` for work written piece by piece: an existing one this tool
    wrote is removed first (the caller checked the user asked for that); any other is refused."""
    path = Path(path)
    if path.exists() and any(path.iterdir()):
        if not is_ours(path):
            raise OutputError(f"{path}: exists and was not written by alter-sim; refusing to replace it")
        _refuse_foreign(path, "output")
        shutil.rmtree(path)
    path.mkdir(parents=True, exist_ok=True)
    mark(path)
    return path


def staging_dir(out: Path) -> Path:
    """A new, empty sibling of ``out`` (hidden, unique) to write into before ``publish``."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    return Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))


def publish(tmp: Path, out: Path) -> None:
    """Mark ``tmp`` and rename it to ``out``, replacing an ``out`` this tool wrote (any other is refused and
    ``tmp`` removed)."""
    tmp, out = Path(tmp), Path(out)
    try:
        mark(tmp)
        if out.exists() and any(out.iterdir()):
            if not is_ours(out):
                raise OutputError(f"{out}: exists and was not written by alter-sim; refusing to replace it")
            _refuse_foreign(out, "output")
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            out.rename(old / out.name)
        tmp.rename(out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def write_atomically(out: Path, write) -> None:
    """``write(tmp)`` into a hidden sibling of ``out``, then publish it as ``out`` (replacing only what this
    tool wrote); nothing of it is left behind if ``write`` fails."""
    tmp = staging_dir(out)
    try:
        write(tmp)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    publish(tmp, out)


def write_file_atomically(out: Path, text: str) -> None:
    """``text`` into a hidden sibling of the file ``out``, then renamed onto it: a reader never sees half."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.partial")
    try:
        tmp.write_text(text)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
