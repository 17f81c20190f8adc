"""Where the book keeps its recordings: ``book/recordings/<notebook>_<what>.rrd`` of the repository.

The notebooks write their recordings there and the book embeds them from there; the folder is found
by walking up from the current directory to ``book/_config.yml`` (or set by
``$DOSTUDY_RECORDINGS_DIR``). A notebook imports ``from dostudy.io.book import recording_path``;
outside the repository (an installed package) the search raises a :class:`RecordingError` that says
to set the variable.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from ..errors import InvalidParameterError, RecordingError

__all__ = ["RECORDINGS_DIR_ENV", "book_recordings_dir", "recording_path", "repository_root"]

#: Environment variable that overrides where :func:`book_recordings_dir` points.
RECORDINGS_DIR_ENV = "DOSTUDY_RECORDINGS_DIR"

_NAME = re.compile(r"^[A-Za-z0-9_.\-]+$")


def repository_root(start=None) -> Path:
    """The folder holding ``book/_config.yml`` above ``start`` (default: the current directory).

    Raises
    ------
    RecordingError
        No ``book/_config.yml`` above ``start``.
    """
    here = Path(start if start is not None else Path.cwd()).resolve()
    for d in (here, *here.parents):
        if (d / "book" / "_config.yml").is_file():
            return d
    raise RecordingError(f"no book/_config.yml above {str(here)!r}: run from inside the dostudy repository")


def book_recordings_dir(start=None, *, create: bool = True) -> Path:
    """The folder the book embeds recordings from: ``<repo>/book/recordings``.

    Parameters
    ----------
    start : str or Path, optional
        Where to start looking upwards for ``book/_config.yml`` (default: the current
        directory, which is ``notebooks/`` when a notebook runs).  The environment
        variable ``DOSTUDY_RECORDINGS_DIR`` overrides the search.
    create : bool, default True
        Create the folder if it does not exist.

    Raises
    ------
    RecordingError
        If no ``book/_config.yml`` is found above ``start`` and the variable is unset.
    """
    env = os.environ.get(RECORDINGS_DIR_ENV)
    if env:
        out = Path(env)
    else:
        try:
            out = repository_root(start) / "book" / "recordings"
        except RecordingError as exc:
            raise RecordingError(f"{exc}, or set {RECORDINGS_DIR_ENV}") from None
    if create:
        out.mkdir(parents=True, exist_ok=True)
    return out


def recording_path(name: str, start=None) -> Path:
    """Path of the book recording ``name`` (``"<notebook>_<what>.rrd"``) in :func:`book_recordings_dir`.

    Raises
    ------
    InvalidParameterError
        If ``name`` is not a bare file name ending in ``.rrd``.
    """
    if not isinstance(name, str) or not name.endswith(".rrd") or name == ".rrd" or not _NAME.match(name):
        raise InvalidParameterError(
            f"recording name {name!r} must be a bare file name ending in '.rrd' "
            "made of letters, digits, '_', '-' and '.'"
        )
    return book_recordings_dir(start) / name
