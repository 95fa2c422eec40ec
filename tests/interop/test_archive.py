"""cosim.archive: a zip archive appears at its path only once complete (staged, then os.replace)."""

from __future__ import annotations

import zipfile

import pytest

from ppc_cosim.cosim.archive import atomic_zip, zip_folder


def test_atomic_zip_writes_the_archive_only_when_complete(tmp_path):
    """While the block runs the old file is untouched; afterwards it holds exactly what was written."""
    path = tmp_path / "sub" / "out.zip"
    with atomic_zip(path) as archive:
        archive.writestr("a.txt", b"first")
        archive.writestr("dir/b.bin", bytes(range(256)))
        assert not path.exists()
    with zipfile.ZipFile(path) as written:
        assert written.namelist() == ["a.txt", "dir/b.bin"]
        assert written.read("dir/b.bin") == bytes(range(256))
        assert {info.compress_type for info in written.infolist()} == {zipfile.ZIP_DEFLATED}
    assert [p.name for p in path.parent.iterdir()] == ["out.zip"]


def test_atomic_zip_leaves_the_old_file_on_error(tmp_path):
    """An error inside the block keeps the previous file byte for byte and removes the staged one."""
    path = tmp_path / "out.zip"
    path.write_bytes(b"old content")
    with pytest.raises(RuntimeError, match="stop"), atomic_zip(path) as archive:
        archive.writestr("a.txt", b"new")
        raise RuntimeError("stop")
    assert path.read_bytes() == b"old content"
    assert [p.name for p in tmp_path.iterdir()] == ["out.zip"]


def test_zip_folder_names_the_files_relative_and_sorted(tmp_path):
    """zip_folder stores every file (no folder entries) under its path relative to the root, sorted."""
    root = tmp_path / "root"
    for name, text in (("z.txt", "z"), ("b/y.txt", "y"), ("a/deep/x.txt", "x")):
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text, encoding="utf-8")
    (root / "empty").mkdir()
    zip_folder(root, tmp_path / "out.zip")
    with zipfile.ZipFile(tmp_path / "out.zip") as written:
        assert written.namelist() == ["a/deep/x.txt", "b/y.txt", "z.txt"]
        assert written.read("a/deep/x.txt") == b"x"


def test_two_writers_of_one_archive_stage_separate_files(tmp_path):
    """Two atomic_zip blocks open on one path at once stage two different files; each completes, the
    last to close wins, and no staged file is left."""
    path = tmp_path / "out.zip"
    with atomic_zip(path) as first:
        first.writestr("a.txt", b"first")
        with atomic_zip(path) as second:
            second.writestr("a.txt", b"second")
            staged = sorted(p.name for p in tmp_path.iterdir())
        assert len(staged) == 2 and all(name.startswith("out.zip.") for name in staged)
    with zipfile.ZipFile(path) as written:
        assert written.read("a.txt") == b"first"
    assert [p.name for p in tmp_path.iterdir()] == ["out.zip"]
