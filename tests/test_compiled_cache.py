"""compiled.cache: only 64-hex-digit folders are entries; an entry loads only when its
manifest matches its files and it is this user's; clearing removes entries and nothing else."""

from __future__ import annotations

import hashlib
import json

import pytest

from casadi_interp.compiled import cache
from casadi_interp.errors import CodegenError

KEY = "ab" * 32


def _entry(root, key=KEY, payload=b"not really a library"):
    e = root / key
    e.mkdir(mode=0o700)
    (e / "lib.so").write_bytes(payload)
    man = {"key": key, "library": "lib.so",
           "files": {"lib.so": {"size": len(payload),
                                "sha256": hashlib.sha256(payload).hexdigest()}}}  # fmt: skip
    (e / "manifest.json").write_text(json.dumps(man))
    return e


def test_entries_info_and_clear_touch_only_the_caches_folders(tmp_path):
    root = tmp_path / "c"
    root.mkdir(mode=0o700)
    _entry(root)
    _entry(root, "cd" * 32)
    (root / "mine").mkdir()
    (root / "notes.txt").write_text("keep")
    assert [p.name for p in cache.cache_entries(root)] == [KEY, "cd" * 32]
    info = cache.cache_info(root)
    assert info["entries"] == 2 and info["bytes"] > 2 * len(b"not really a library")
    assert cache.clear_cache(root) == (2, info["bytes"])
    assert sorted(p.name for p in root.iterdir()) == ["mine", "notes.txt"]


def test_a_matching_entry_verifies_and_a_changed_file_is_deleted(tmp_path):
    e = _entry(tmp_path)
    e.parent.chmod(0o700)
    assert cache.verified_entry(e, KEY) == e / "lib.so"
    assert cache.verified_entry(e, "ef" * 32) is None and not e.exists()  # another key
    e = _entry(tmp_path)
    (e / "lib.so").write_bytes(b"not really a librarY")  # same size, other hash
    assert cache.verified_entry(e, KEY) is None and not e.exists()


def test_foreign_names_why_a_folder_is_not_this_users_alone(tmp_path):
    d = tmp_path / "d"
    d.mkdir(mode=0o700)
    assert cache.foreign(d) == ""
    d.chmod(0o777)
    assert "writable by others" in cache.foreign(d)
    link = tmp_path / "link"
    link.symlink_to(d)
    assert cache.foreign(link, follow=False) == "is a symbolic link"


def test_cache_dir_refuses_a_folder_others_can_write(tmp_path, monkeypatch):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    monkeypatch.setenv(cache.CACHE_ENV, str(shared))
    assert cache.cache_location() == shared
    with pytest.raises(CodegenError, match="writable by others"):
        cache.cache_dir()
