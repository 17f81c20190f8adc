"""Tests of dostudy.io.book: where the book keeps its recordings."""

from __future__ import annotations

import pytest

from dostudy.errors import InvalidParameterError, RecordingError
from dostudy.io.book import RECORDINGS_DIR_ENV, book_recordings_dir, recording_path, repository_root


def test_book_recordings_dir_search_and_override(tmp_path, monkeypatch):
    monkeypatch.delenv(RECORDINGS_DIR_ENV, raising=False)
    (tmp_path / "book").mkdir()
    (tmp_path / "book" / "_config.yml").write_text("title: t\n")
    nb_dir = tmp_path / "notebooks"
    nb_dir.mkdir()
    assert book_recordings_dir(nb_dir) == tmp_path / "book" / "recordings"
    assert (tmp_path / "book" / "recordings").is_dir()
    assert recording_path("01_x_bode.rrd", nb_dir) == tmp_path / "book" / "recordings" / "01_x_bode.rrd"
    monkeypatch.setenv(RECORDINGS_DIR_ENV, str(tmp_path / "elsewhere"))
    assert book_recordings_dir(nb_dir) == tmp_path / "elsewhere"


def test_book_recordings_dir_not_found(tmp_path, monkeypatch):
    monkeypatch.delenv(RECORDINGS_DIR_ENV, raising=False)
    with pytest.raises(RecordingError, match="book/_config.yml"):
        book_recordings_dir(tmp_path)


@pytest.mark.parametrize("name", ["a/b.rrd", "x.txt", ".rrd", "a b.rrd", 3])
def test_recording_path_rejects_bad_names(name):
    with pytest.raises(InvalidParameterError):
        recording_path(name)


def test_repository_root(tmp_path):
    (tmp_path / "book").mkdir()
    (tmp_path / "book" / "_config.yml").write_text("title: t\n")
    (tmp_path / "notebooks" / "deep").mkdir(parents=True)
    assert repository_root(tmp_path / "notebooks" / "deep") == tmp_path
    with pytest.raises(RecordingError, match="book/_config.yml"):
        repository_root(tmp_path.parent)
