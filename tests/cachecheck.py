"""Checks the on-disk caches' tests share (engine/io/disk_cache.py's trust rules, seen through
each cache's own lookup)."""

from __future__ import annotations

import os


def damage(entry, how: str) -> None:
    """Damage the entry file: "truncate" it to half, or "flip" a bit in its middle."""
    blob = bytearray(entry.read_bytes())
    if how == "truncate":
        blob = blob[:len(blob) // 2]
    else:
        blob[len(blob) // 2] ^= 0x08
    entry.write_bytes(bytes(blob))


def foreign_entries_are_not_read(cache, entry, lookup, tmp_path) -> None:
    """``lookup(key)`` of the good entry file ``entry`` in the cache folder ``cache`` gives
    nothing once others may write the folder, once the entry is a symlink (removed, its target
    left) or a FIFO (never waited on)."""
    key = entry.name[:-len(entry.suffix)]
    cache.chmod(0o777)  # others may write the folder: nothing in it is trusted
    assert lookup(key) is None
    cache.chmod(0o700)
    target = tmp_path / "target"
    entry.rename(target)
    entry.symlink_to(target)
    assert lookup(key) is None  # a symlink is not followed: it is removed
    assert not entry.is_symlink() and target.exists()
    os.mkfifo(entry)
    assert lookup(key) is None  # a FIFO is never waited on
