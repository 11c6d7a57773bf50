"""Small helpers shared by every layer: atomic file writes, TOML reading, read-only arrays."""

from __future__ import annotations

import math
import os
import re
import stat
import sys
import tempfile
import threading
import warnings
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any, Generic, TypeVar

import numpy as np

from .errors import CasadiInterpError, InputError, UnitsWarning
from .tolerances import ROTATION_TOL

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = ["as_array", "as_number", "atomic_write", "check_angles", "check_position", "evict_lru",
           "finite_vec3", "read_limited", "read_toml", "readonly", "units_checked", "units_hint",
           "warn_units", "warn_user"]


def atomic_write(path: str | Path, data: str | bytes) -> None:
    """Write to a temporary file beside ``path``, then rename: readers never see half a file."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    except OSError as e:
        raise InputError(f"cannot write {str(path)!r}: {e.strerror}") from e
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes files owner-only; outputs are ordinary
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


#: the largest robot or problem file read [bytes]: real ones are kilobytes (a URDF of a
#: humanoid ~1 MB); beyond it a file from a stranger is refused before it is read
MAX_FILE_BYTES = 10 * 1024 * 1024


def read_limited(path: str | Path, what: str, error: type[CasadiInterpError] = InputError,
                 limit: int = MAX_FILE_BYTES) -> bytes:  # fmt: skip
    """The bytes of a regular file of at most ``limit`` bytes; otherwise ``error`` naming
    ``what``, the path and the size (a device, a FIFO or a huge file is never read)."""
    p = Path(path)
    try:
        st = p.stat()
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{what} {str(p)!r}: not a regular file")
        if st.st_size > limit:
            raise error(f"{what} {str(p)!r}: {st.st_size / 2**20:.1f} MB is beyond the"
                        f" {limit / 2**20:g} MB a robot or problem file may have")  # fmt: skip
        with open(p, "rb") as f:
            data = f.read(limit + 1)
    except OSError as e:
        raise error(f"{what} {str(p)!r}: cannot read the file ({e.strerror})") from e
    if len(data) > limit:  # grew while read
        raise error(f"{what} {str(p)!r}: beyond the {limit / 2**20:g} MB a file may have")
    return data


def read_toml(path: str | Path, what: str = "problem file",
              error: type[CasadiInterpError] = InputError) -> tuple[dict, str]:  # fmt: skip
    """Parse a TOML file into (data, text); errors name the file, line and column."""
    p = Path(path)
    data = read_limited(p, what, error)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{what} {str(p)!r}: not UTF-8 text ({e.reason})") from e
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as e:
        line, col = getattr(e, "lineno", None), getattr(e, "colno", None)
        msg = getattr(e, "msg", None) or str(e)
        m = re.search(r"\s*\(at line (\d+), column (\d+)\)\s*$", msg)
        if m:
            line, col = line or int(m.group(1)), col or int(m.group(2))
            msg = msg[: m.start()]
        if line is None:  # "at end of document" and the like
            line = text.count("\n") + 1
            col = len(text) - text.rfind("\n")
        raise error(
            f"{what} {str(p)!r}: TOML syntax error at line {line}, column {col}: {msg}"
        ) from e


def evict_lru(cache: OrderedDict, size: int) -> None:
    """Drop the least recently used entries of ``cache`` beyond ``size`` (a race between
    threads can only empty it sooner, never fail)."""
    while len(cache) > size:
        try:
            cache.popitem(last=False)
        except KeyError:  # emptied by another thread meanwhile
            break


def readonly(a: Any) -> np.ndarray:
    """A float copy of ``a`` that cannot be written to."""
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def as_number(value: Any, what: str, unit: str, error: type[CasadiInterpError] = InputError,
              minimum: float | None = None, hint: str = "") -> float:  # fmt: skip
    """``value`` as a finite float (>= ``minimum`` if given); otherwise ``error`` naming
    ``what``, the value and its unit."""
    try:
        x = float(value)
    except (TypeError, ValueError) as e:
        raise error(f"{what}: expected a number [{unit}], got {value!r}") from e
    if not np.isfinite(x):
        raise error(f"{what}: {value!r} must be finite [{unit}]")
    if minimum is not None and x < minimum:
        raise error(f"{what}: {value!r} must be a finite number >= {minimum:g} [{unit}]{hint}")
    return x


def finite_vec3(value: Any, what: str, error: type[CasadiInterpError] = InputError,
                unit: str = "") -> np.ndarray:  # fmt: skip
    """``value`` as 3 finite floats; otherwise ``error`` naming ``what`` (``unit``, e.g. " [m]",
    goes into the message)."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise error(f"{what}: expected 3 numbers{unit}, got {value!r}") from e
    if a.shape != (3,):
        raise error(f"{what}: expected shape (3,), got {a.shape} ({value!r})")
    if not np.all(np.isfinite(a)):
        raise error(f"{what}: {a.tolist()} must be finite")
    return a


def as_rotation(R: Any, what: str, error: type[CasadiInterpError] = InputError) -> np.ndarray:
    """A 3x3 rotation matrix as float, checked (R Rᵀ = I to :data:`.tolerances.ROTATION_TOL`,
    det +1) and made exactly orthonormal (kept bit for bit when it is to round-off);
    ``error`` names the failure."""
    try:
        R = np.asarray(R, dtype=float)
    except (TypeError, ValueError) as e:
        raise error(f"{what}: expected a 3x3 rotation matrix, got {R!r}") from e
    if R.shape != (3, 3):
        raise error(f"{what}: expected a 3x3 rotation matrix, got shape {R.shape}")
    if not np.all(np.isfinite(R)):
        raise error(f"{what}: matrix has non-finite entries")
    err = np.abs(R @ R.T - np.eye(3)).max()
    if err > ROTATION_TOL or np.linalg.det(R) < 0:
        raise error(
            f"{what}: not a rotation matrix (|R Rᵀ − I| = {err:.3g}, det = {np.linalg.det(R):.6g});"
            " need R Rᵀ = I and det R = +1"
        )
    if err <= 1e-14:  # orthonormal to round-off already: kept bit for bit (a saved or sent
        return R.copy()  # target rebuilds exactly, and so does its plan)
    U, _, Vt = np.linalg.svd(R)  # remove round-off so the target is exactly orthonormal
    return U @ Vt


def as_array(value: Any, shape: tuple[int, ...], what: str,
             error: type[CasadiInterpError] = InputError) -> np.ndarray:  # fmt: skip
    """``value`` as a float array of exactly ``shape``; otherwise ``error`` naming ``what``."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise error(f"{what}: expected numbers of shape {shape}, got {value!r}") from e
    if a.shape != shape:
        raise error(f"{what}: expected shape {shape}, got {a.shape}")
    return a


#: the units rule (one for Python, problem files and the command line): an angle given in rad
#: beyond one turn in magnitude is probably in degrees, a position beyond FAR [m] from the base
#: origin probably in millimetres. Joint ranges get two turns (real axes span up to ±400°,
#: e.g. the IRB-120's axis 6).
TURN = 2 * math.pi
FAR = 10.0
_PKG = os.path.dirname(os.path.abspath(__file__))


def warn_user(message: str, category: type[Warning]) -> None:
    """``warnings.warn(message, category)`` located at the first caller outside the package
    (so that the default filter shows it once per place in the user's code)."""
    level = 2
    f: FrameType | None = sys._getframe(1)
    while f is not None and (f.f_code.co_filename.startswith(_PKG)
                             or f.f_code.co_filename.startswith("<")):  # fmt: skip
        f, level = f.f_back, level + 1
    warnings.warn(message, category, stacklevel=level)


def warn_units(message: str) -> None:
    """A :class:`UnitsWarning` at the user's call (:func:`warn_user`)."""
    warn_user(message, UnitsWarning)


def _shown(values: np.ndarray) -> str:
    return " ".join(f"{v:g}" for v in values)


def check_angles(values: Any, what: str, hint: str = "convert them with np.radians",
                 angular: Any = None, turns: int = 1) -> bool:  # fmt: skip
    """Warn (:class:`UnitsWarning`) when an angle of ``values`` [rad] (only where ``angular``
    is true, if given) exceeds ``turns`` · 2π in magnitude: probably degrees. True if it
    warned."""
    a = np.asarray(values, dtype=float).ravel()
    mask = np.isfinite(a) & (np.abs(a) > turns * TURN * (1 + 1e-9))
    if angular is not None:
        mask &= np.asarray(angular, dtype=bool).ravel()
    if not mask.any():
        return False
    limit = "2π" if turns == 1 else f"{turns}·2π"
    warn_units(f"{what} {_shown(a)}: {a[mask][0]:g} rad is more than {limit} in magnitude; if"
               f" these angles are in degrees, {hint}")  # fmt: skip
    return True


def check_position(values: Any, what: str, hint: str = "divide by 1000 (positions are in m)"
                   ) -> bool:  # fmt: skip
    """Warn (:class:`UnitsWarning`) when the point ``values`` [m] lies beyond FAR from the base
    origin: probably millimetres. True if it warned."""
    a = np.asarray(values, dtype=float).ravel()
    d = float(np.linalg.norm(a)) if np.all(np.isfinite(a)) else 0.0
    if d <= FAR:
        return False
    warn_units(f"{what} {_shown(a)}: {d:.4g} m from the base origin is more than {FAR:g} m; if"
               f" it is in millimetres, {hint}")  # fmt: skip
    return True


@contextmanager
def units_checked() -> Iterator[None]:
    """Silence the Python-level units warnings inside: for values a file or the command line
    gave, which their loader checked already (naming the key and the unit switch to use)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnitsWarning)
        yield


def units_hint(name: str) -> str:
    """What a problem file's key (or the flag that set it, ``--…``) should do about degrees."""
    return "add --deg" if name.startswith("--") else 'set angle_unit = "deg"'


def file_to_write(path: str | Path) -> Path:
    """``path`` as a file to create: its folder must exist; an InputError names it otherwise."""
    p = Path(path)
    if p.is_dir():
        raise InputError(f"cannot write {str(p)!r}: it is a folder")
    if not p.parent.is_dir():
        raise InputError(f"cannot write {str(p)!r}: folder {str(p.parent)!r} does not exist")
    return p


_T = TypeVar("_T")

#: held while CasADi graphs are built: building them (symbols, jacobians, Opti) is not safe
#: from two threads at once (a thread-pool batch crashed in ``ca.jacobian``); evaluating
#: built functions is, and takes no lock
GRAPH_LOCK = threading.RLock()


class graph_property(Generic[_T]):  # noqa: N801 - used as a decorator, like cached_property
    """A cached property whose value — a CasADi graph — is built once, under
    :data:`GRAPH_LOCK` only (``functools.cached_property`` would add a lock of its own per
    class: two locks taken in either order can deadlock)."""

    def __init__(self, fn: Callable[[Any], _T]):
        self.fn, self.name, self.__doc__ = fn, fn.__name__, fn.__doc__

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, instance: Any, owner: type | None = None) -> _T:
        if instance is None:
            return self  # type: ignore[return-value]
        cache = instance.__dict__
        if self.name not in cache:
            with GRAPH_LOCK:
                if self.name not in cache:
                    cache[self.name] = self.fn(instance)
        return cache[self.name]
