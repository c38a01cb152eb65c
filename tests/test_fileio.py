"""Atomic writes: the whole file or none, with a plain file's permissions."""

import stat

import pytest

from gaitsynth import fileio


def test_an_atomic_write_has_the_permissions_of_a_plain_write(tmp_path):
    fileio.atomic_write_text(tmp_path / "a.json", "{}\n")
    (tmp_path / "b.json").write_text("{}\n")
    mode = lambda p: stat.S_IMODE(p.stat().st_mode)  # noqa: E731
    assert mode(tmp_path / "a.json") == mode(tmp_path / "b.json") == 0o666 & ~fileio.UMASK


def test_a_failed_write_leaves_neither_file_nor_temp_file(tmp_path, monkeypatch):
    def boom(*a):
        raise OSError("disk full")

    monkeypatch.setattr(fileio.os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        fileio.atomic_write_text(tmp_path / "a.json", "{}\n")
    assert list(tmp_path.iterdir()) == []
