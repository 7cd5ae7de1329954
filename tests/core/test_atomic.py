"""Atomic writes (walkassist.core.atomic): complete or absent, with the user's usual file modes."""

import os
import stat

import pytest

from walkassist.core.atomic import atomic_write_text, replace_directory
from walkassist.errors import InputError


@pytest.fixture(params=[0o022, 0o077, 0o002])
def umask(request):
    previous = os.umask(request.param)
    yield request.param
    os.umask(previous)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_files_and_folders_get_the_modes_open_and_mkdir_would_give(tmp_path, umask):
    atomic_write_text(tmp_path / "summary.json", "{}\n")
    with open(tmp_path / "plain.txt", "w") as handle:
        handle.write("x")
    (tmp_path / "plain").mkdir()
    replace_directory(tmp_path / "result", "marker", lambda tmp: (tmp / "marker").write_text("1"))
    assert _mode(tmp_path / "summary.json") == _mode(tmp_path / "plain.txt") == 0o666 & ~umask
    assert _mode(tmp_path / "result") == _mode(tmp_path / "plain") == 0o777 & ~umask
    assert _mode(tmp_path / "result" / "marker") == 0o666 & ~umask


def test_a_failed_write_leaves_the_previous_result(tmp_path):
    replace_directory(tmp_path / "r", "m", lambda tmp: (tmp / "m").write_text("old"))

    def failing(tmp):
        (tmp / "m").write_text("new")
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError):
        replace_directory(tmp_path / "r", "m", failing)
    assert (tmp_path / "r" / "m").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]  # no temporary folder left
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "x").write_text("mine")
    with pytest.raises(InputError):
        replace_directory(tmp_path / "other", "m", lambda tmp: None)  # not a result: never replaced
