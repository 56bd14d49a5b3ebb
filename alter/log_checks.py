"""Checks on a sensor log's files (``docs/log-format.md``) before anything trusts them: ``log.json`` and the
``.npz`` arrays are checked for size, type, exact shape and finite values, and each array's declared size is
compared with what ``log.json`` counts before a byte of it is read, so a hostile or broken log fails with a
one-line ``LogError`` naming the file and the field, never with another exception or a huge allocation.
Imports only the standard library and numpy."""

from __future__ import annotations

import json
import lzma
import math
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

FORMAT, VERSION = "alter-sensor-log", 1
MAX_META_BYTES = 16 * 2**20
"""A ``log.json`` larger than this (bytes) is refused before it is read."""
MAX_COUNTS = {"odometry": 500_000, "camera": 50_000, "lidar": 50_000}
"""Most entries each stream may count (odometry at 100 Hz, camera and LiDAR at 10 Hz: about 1.4 hours), so
that checking the largest index a log may declare stays within a few hundred MB."""
MAX_NPY_HEADER = 10_000
"""Most bytes of one ``.npy`` header (numpy's own default)."""
READ_ERRORS = (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError, ValueError, KeyError, TypeError,
               NotImplementedError, RuntimeError, zlib.error, lzma.LZMAError, struct.error)
"""What zipfile and numpy raise on a damaged archive (a flipped byte can name an unsupported or encrypted
compression, or break the deflate stream)."""
REAL_KINDS = "fiu"
"""Array dtype kinds a log may use: float, signed and unsigned integer (not bool, complex, text or object)."""


class LogError(ValueError):
    """The directory is not a readable sensor log; the message says what is wrong and where."""


def one_line(e: BaseException, limit: int = 200) -> str:
    """An exception as ``Type: message`` on one line, at most ``limit`` characters."""
    text = " ".join(f"{type(e).__name__}: {e}".split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def show(value: object) -> str:
    """A short one-line description of a JSON value, for an error message."""
    if isinstance(value, list | dict):
        return f"a JSON {'array' if isinstance(value, list) else 'object'} of {len(value)}"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


# --- log.json -------------------------------------------------------------------------------------------------


def read_meta(path: Path) -> dict:
    """``log.json`` parsed and checked: a JSON object of the right format and version, with a finite 4x4
    ``T_base_lidar`` and ``counts`` of each stream (the rest, e.g. ``source``, is free-form)."""
    meta = _parse_json(path, read_bounded(path, MAX_META_BYTES, "log.json"))
    if not isinstance(meta, dict):
        raise LogError(f"{path}: must hold a JSON object, got {show(meta)}")
    fmt, ver = meta.get("format"), meta.get("version")
    if fmt != FORMAT or type(ver) is not int or ver != VERSION:
        raise LogError(f"{path}: format {show(fmt)} version {show(ver)}, expected {FORMAT!r} version {VERSION}")
    transform(path, "T_base_lidar", _field(path, meta, "T_base_lidar"))
    counts(path, _field(path, meta, "counts"))
    return meta


def read_bounded(path: Path, limit: int, what: str) -> bytes:
    """A file's bytes (``OSError`` as ``LogError``), refused unread when larger than ``limit`` bytes."""
    try:
        if not path.is_file():  # a FIFO or a device would block or never end
            raise LogError(f"{path}: missing or unreadable {what} (not a regular file)")
        size = path.stat().st_size
        if size > limit:
            raise LogError(f"{path}: {size} bytes, more than the {limit} allowed")
        with path.open("rb") as f:
            data = f.read(limit + 1)
    except OSError as e:
        raise LogError(f"{path}: missing or unreadable {what} ({one_line(e)})") from None
    if len(data) > limit:
        raise LogError(f"{path}: grew past {limit} bytes while being read")
    return data


def _parse_json(path: Path, raw: bytes) -> object:
    """UTF-8 JSON text parsed; a nesting bomb or an integer too long to convert is a ``LogError`` too."""
    try:
        return json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise LogError(f"{path}: not UTF-8 text (byte {e.start}: {e.reason})") from None
    except RecursionError:
        raise LogError(f"{path}: JSON nested too deeply to be a log's metadata") from None
    except ValueError as e:  # JSONDecodeError, and Python's 4300-digit limit on int literals
        raise LogError(f"{path}: not valid JSON ({one_line(e)})") from None


def _field(path: Path, meta: dict, key: str) -> object:
    if key not in meta:
        raise LogError(f"{path}: {key} missing (see docs/log-format.md)")
    return meta[key]


def finite_number(x: object) -> float | None:
    """``x`` as a float when it is a finite JSON number (not a bool), else None."""
    if isinstance(x, bool) or not isinstance(x, int | float):
        return None
    try:
        f = float(x)
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def transform(path: Path, name: str, value: object) -> np.ndarray:
    """A JSON 4x4 nested list of finite numbers with last row [0, 0, 0, 1], as a float64 array."""
    if not (isinstance(value, list) and len(value) == 4):
        raise LogError(f"{path}: {name} must be a 4x4 nested list of numbers, got {show(value)}")
    for j, row in enumerate(value):
        if not (isinstance(row, list) and len(row) == 4):
            raise LogError(f"{path}: {name} must be a 4x4 nested list of numbers, row {j} is {show(row)}")
    flat = [x for r in value for x in r]
    numbers = [finite_number(x) for x in flat]
    if None in numbers:
        raise LogError(f"{path}: {name} must hold finite numbers, got {show(flat[numbers.index(None)])}")
    T = np.array(numbers, np.float64).reshape(4, 4)
    if not np.allclose(T[3], [0, 0, 0, 1]):
        raise LogError(f"{path}: {name} must have last row [0, 0, 0, 1], got {T[3].tolist()}")
    return T


def counts(path: Path, value: object) -> dict[str, int]:
    """``counts``: a JSON object with an integer 0..MAX_COUNTS[stream] for each of odometry, camera and lidar."""
    if not isinstance(value, dict):
        raise LogError(f'{path}: counts must be {{"odometry": N, "camera": F, "lidar": S}}, got {show(value)}')
    for stream, most in MAX_COUNTS.items():
        n = value.get(stream)
        if type(n) is not int or not 0 <= n <= most:
            raise LogError(f"{path}: counts.{stream} must be an integer in 0..{most}, got {show(n)}")
    return {s: value[s] for s in ("odometry", "camera", "lidar")}


# --- .npz arrays ------------------------------------------------------------------------------------------------


def read_npz(path: Path, shapes: dict[str, tuple[int | None, ...]], max_rows: int, what: str,
             max_file_bytes: int) -> dict[str, np.ndarray]:
    """The named arrays of an ``.npz``, each checked (real numeric dtype, exact shape: None is any length up to
    ``max_rows``, declared size) from its header before its data is read, then read and checked finite. The
    file itself may hold at most ``max_file_bytes``."""
    if not path.is_file():
        raise LogError(f"{path}: unreadable {what} (no such file)")
    try:
        if (size := path.stat().st_size) > max_file_bytes:
            raise LogError(f"{path}: {size} bytes, more than the {max_file_bytes} its arrays can need")
        with zipfile.ZipFile(path) as zf:
            return {key: _member(path, zf, key, shape, max_rows) for key, shape in shapes.items()}
    except LogError:
        raise
    except READ_ERRORS as e:
        raise LogError(f"{path}: unreadable {what} ({one_line(e)})") from None


def _member(path: Path, zf: zipfile.ZipFile, key: str, want: tuple[int | None, ...], max_rows: int) -> np.ndarray:
    """One array of an open ``.npz``: header checked against ``want`` and the member's size, then read."""
    try:
        info = zf.getinfo(key + ".npy")
    except KeyError:
        held = sorted(n.removesuffix(".npy") for n in zf.namelist())[:8]
        raise LogError(f"{path}: no array {key!r} (holds {held})") from None
    with zf.open(info) as fp:
        shape, _, dtype = _header(fp)
        header_bytes = fp.tell()
    _check_header(path, key, shape, dtype, want, max_rows)
    declared = header_bytes + math.prod(shape) * dtype.itemsize
    if info.file_size != declared:
        raise LogError(f"{path}: {key} holds {info.file_size} bytes, its header declares {declared}")
    with zf.open(info) as fp:
        array = np.lib.format.read_array(fp, allow_pickle=False, max_header_size=MAX_NPY_HEADER)
        fp.read(1)  # reaching the end makes zipfile check the member's CRC: a flipped data byte is caught
    return array


def _header(fp) -> tuple[tuple[int, ...], bool, np.dtype]:
    """(shape, fortran_order, dtype) from a ``.npy`` stream's header, nothing of the data read."""
    version = np.lib.format.read_magic(fp)
    if version == (1, 0):
        return np.lib.format.read_array_header_1_0(fp, max_header_size=MAX_NPY_HEADER)
    if version == (2, 0):
        return np.lib.format.read_array_header_2_0(fp, max_header_size=MAX_NPY_HEADER)
    raise ValueError(f".npy format version {version} is not supported (1.0 and 2.0 are)")


def _check_header(path: Path, key: str, shape: tuple[int, ...], dtype: np.dtype, want: tuple[int | None, ...],
                  max_rows: int) -> None:
    if dtype.kind not in REAL_KINDS:
        raise LogError(f"{path}: {key} has dtype {dtype}, expected a real number type (float or int)")
    if any(s < 0 for s in shape):
        raise LogError(f"{path}: {key} has a negative shape {shape}")
    expected = str(tuple("N" if w is None else w for w in want)).replace("'", "")
    if len(shape) != len(want) or any(w is not None and s != w for s, w in zip(shape[1:], want[1:], strict=True)):
        raise LogError(f"{path}: {key} has shape {shape}, expected {expected}")
    if want[0] is not None and shape[0] != want[0]:
        raise LogError(f"{path}: {key} has {shape[0]} entries, log.json counts {want[0]}")
    if shape[0] > max_rows:
        raise LogError(f"{path}: {key} has {shape[0]} entries, more than the {max_rows} allowed")


def first_bad(ok: np.ndarray) -> int | None:
    """Index of the first row of ``ok`` (rows, ...) bool that is not all True, or None."""
    rows = ok.reshape(len(ok), -1).all(axis=1) if ok.size else np.ones(len(ok), bool)
    return None if rows.all() else int(np.argmin(rows))


def as_finite(path: Path, key: str, a: np.ndarray, dtype: type[np.floating]) -> np.ndarray:
    """``a`` converted to ``dtype``, refused if an entry is NaN or infinite (or overflows the type)."""
    with np.errstate(over="ignore", invalid="ignore"):
        a = a.astype(dtype, copy=False)
    if (i := first_bad(np.isfinite(a))) is not None:
        raise LogError(f"{path}: {key}[{i}] is not finite (as {np.dtype(dtype).name})")
    return a


def check_sorted(path: Path, key: str, t: np.ndarray) -> None:
    """Times must not decrease: the replay merges the streams assuming each is in time order."""
    if (i := first_bad(np.diff(t) >= 0)) is not None:
        raise LogError(f"{path}: {key}[{i + 1}] = {float(t[i + 1])!r} s comes before {key}[{i}] = {float(t[i])!r} s, "
                       f"times must not decrease")


def check_poses(path: Path, key: str, T: np.ndarray) -> None:
    """Every (4,4) transform of ``T`` (N,4,4) has last row [0, 0, 0, 1] (as ``alter.frames`` requires)."""
    if (i := first_bad(np.isclose(T[:, 3], [0, 0, 0, 1]))) is not None:
        raise LogError(f"{path}: {key}[{i}] must have last row [0, 0, 0, 1], got {T[i, 3].tolist()}")


def check_intrinsics(path: Path, key: str, K: np.ndarray) -> None:
    """Every (3,3) ``K`` has last row [0, 0, 1] and positive focal lengths fx, fy (pixels)."""
    ok = np.isclose(K[:, 2], [0, 0, 1]).all(axis=1) & (K[:, 0, 0] > 0) & (K[:, 1, 1] > 0)
    if (i := first_bad(ok)) is not None:
        raise LogError(f"{path}: {key}[{i}] must have last row [0, 0, 1] and positive fx, fy, got {K[i].tolist()}")


def check_spans(path: Path, t_start: np.ndarray, t_end: np.ndarray) -> None:
    """Every sweep ends no earlier than it starts (s), as ``alter.frames.LidarSweep`` requires."""
    if (i := first_bad(t_end >= t_start)) is not None:
        raise LogError(f"{path}: t_end[{i}] = {float(t_end[i])!r} s is before t_start[{i}] = {float(t_start[i])!r} s")
