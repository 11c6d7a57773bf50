"""The on-disk cache of compiled libraries: where it lives, that it is this user's alone,
its entries (a folder per key with a manifest of sizes and SHA-256), their verification before
anything loads them, and removing them."""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
import shutil
import stat
from pathlib import Path

from ..errors import CodegenError

log = logging.getLogger(__name__)

CACHE_ENV = "CASADI_INTERP_CACHE"
stats = {"compiles": 0, "hits": 0, "compile_time": 0.0}  # this process; for tests, benchmarks


def cache_location() -> Path:
    """Where the cache lives: ``$CASADI_INTERP_CACHE``, else ``$XDG_CACHE_HOME/casadi_interp``
    or ``~/.cache/casadi_interp`` (not created)."""
    env = os.environ.get(CACHE_ENV)
    base = Path(env) if env else Path(os.environ.get("XDG_CACHE_HOME") or "~/.cache")
    return (base if env else base / "casadi_interp").expanduser()


def cache_dir() -> Path:
    """``$CASADI_INTERP_CACHE``, else ``~/.cache/casadi_interp`` (created)."""
    path = cache_location()
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
        if not os.access(path, os.W_OK | os.X_OK):
            raise PermissionError(13, "Permission denied")
    except OSError as e:
        raise CodegenError(
            f"cache directory {str(path)!r} is not writable ({e.strerror}); set {CACHE_ENV} to a"
            " writable folder"
        ) from e
    why = foreign(path)
    if why:  # its libraries could be anyone's: none is loaded from there
        raise CodegenError(f"cache directory {str(path)!r} {why}; compiled code is loaded only"
                           f" from a folder of this user that no one else can write: chmod"
                           f" go-w it or set {CACHE_ENV}")  # fmt: skip
    return path


def _uid(default: int) -> int:
    return os.getuid() if hasattr(os, "getuid") else default  # no uids on Windows


def foreign(path: Path, follow: bool = True) -> str:
    """Why ``path`` may hold files this user did not make ("is owned by uid N", "is writable
    by group or others", "is a symbolic link"), or "" (own, and no one else can write it).
    ``follow``: judge the target of a link (the cache folder itself may be one)."""
    st = path.stat() if follow else path.lstat()
    uid = _uid(st.st_uid)
    if stat.S_ISLNK(st.st_mode):
        return "is a symbolic link"
    if st.st_uid != uid:
        return f"is owned by uid {st.st_uid}, not this user ({uid})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"is writable by others (group or world: mode {stat.filemode(st.st_mode)})"
    return ""


_KEY = re.compile(r"^[0-9a-f]{64}$")  # an entry's folder name: the sha256 key


def _size(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file() and not f.is_symlink())


def cache_entries(root: Path | None = None) -> list[Path]:
    """The entries the cache manages under ``root`` (default :func:`cache_location`): folders
    named by a 64-hex-digit key; anything else in the folder is not the cache's."""
    root = cache_location() if root is None else Path(root)
    if not root.is_dir():
        return []
    return sorted(p for p in root.iterdir() if p.is_dir() and not p.is_symlink()
                  and _KEY.match(p.name))  # fmt: skip


def cache_info(root: Path | None = None) -> dict:
    """{"location", "exists", "entries", "bytes"} of the compiled-NLP cache."""
    root = cache_location() if root is None else Path(root)
    if root.exists() and not root.is_dir():
        raise CodegenError(f"cache location {str(root)!r} is not a folder; set {CACHE_ENV}")
    entries = cache_entries(root)
    try:
        size = sum(_size(e) for e in entries)
    except OSError as e:
        raise CodegenError(f"cache directory {str(root)!r}: cannot read ({e.strerror})") from e
    return {"location": root, "exists": root.is_dir(), "entries": len(entries), "bytes": size}


def clear_cache(root: Path | None = None) -> tuple[int, int]:
    """Remove every entry the cache manages (nothing else); returns (entries, bytes) removed."""
    root = cache_location() if root is None else Path(root)
    info = cache_info(root)
    if info["entries"] and not os.access(root, os.W_OK | os.X_OK):
        raise CodegenError(f"cache directory {str(root)!r} is not writable; nothing removed")
    removed, size = 0, 0
    for entry in cache_entries(root):
        n = _size(entry)
        try:
            shutil.rmtree(entry)
        except OSError as e:
            raise CodegenError(f"cannot remove cache entry {str(entry)!r} ({e.strerror});"
                               f" {removed} entries removed before it") from e  # fmt: skip
        removed, size = removed + 1, size + n
    return removed, size


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def verified_entry(entry: Path, key: str) -> Path | None:
    """The entry's library if its manifest matches the files (sizes and SHA-256, checked before
    anything loads it) and entry and files are this user's, writable by no one else; a bad
    entry is deleted (and the log says it is rebuilt)."""
    if not entry.exists():
        return None
    try:
        why = foreign(entry, follow=False)
        if why:
            raise ValueError(f"the entry {why}")
        man = json.loads((entry / "manifest.json").read_text())
        if man.get("key") != key:
            raise ValueError("key mismatch")
        if man.get("library") not in man["files"]:
            raise ValueError("the library is not among the manifest's files")
        for name, meta in man["files"].items():
            f = entry / name
            if "/" in name or name.startswith("."):
                raise ValueError(f"{name!r} is not a file name of the entry")
            st = f.lstat()  # inside the private entry: this user's regular files, no links
            if not stat.S_ISREG(st.st_mode) or st.st_uid != _uid(st.st_uid):
                raise ValueError(f"{name} is not a regular file of this user")
            if f.stat().st_size != meta["size"] or file_sha256(f) != meta["sha256"]:
                raise ValueError(f"{name} does not match its manifest")
        return entry / man["library"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        log.warning("codegen cache entry %s is stale or corrupt (%s): rebuilding", entry, e)
        shutil.rmtree(entry, ignore_errors=True)
        return None
