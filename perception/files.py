"""Reading user files: bytes, UTF-8 text and TOML, with errors that name the file.

Every reader of a file a user hands to collab starts here, so that a missing, unreadable or
garbled file is a `CollabError` saying which file and what is wrong, never an OSError,
UnicodeDecodeError or RecursionError from inside the standard library.
"""

from __future__ import annotations

import errno
import gzip
import io
import tomllib
import zlib
from pathlib import Path
from typing import Any

from perception.errors import CollabError

#: [bytes] the most a gzip file may decompress to: far beyond any skeleton recording (an hour
#: at 30 Hz is about 70 MB), small enough that a "gzip bomb" cannot exhaust the memory.
MAX_DECOMPRESSED_BYTES = 1 << 30


def is_file(path: Path) -> bool:
    """Path.is_file, False also for a name too long for the system (any other error raises)."""
    try:
        return path.is_file()
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            return False
        raise


def shown(path: Path) -> str:
    """A path for an error message: quoted when it holds a newline or another control character."""
    text = str(path)
    return text if text.isprintable() else repr(text)


def read_bytes(path: Path, what: str = "") -> bytes:
    """The file's bytes; `what` ("robot URDF") says in an error what the file was for."""
    name = f"{what} {shown(path)}" if what else shown(path)
    try:
        return path.read_bytes()
    except OSError as exc:
        raise CollabError(f"cannot read {name}: {exc.strerror or exc}") from exc
    except ValueError as exc:  # a path with a NUL character
        raise CollabError(f"cannot read {name}: not a valid path ({exc})") from exc


def gunzip(raw: bytes, path: Path) -> bytes:
    """The content of gzip data (every member), refusing more than MAX_DECOMPRESSED_BYTES."""
    try:
        with gzip.GzipFile(fileobj=io.BytesIO(raw)) as stream:
            content = stream.read(MAX_DECOMPRESSED_BYTES + 1)
    except (OSError, EOFError, zlib.error) as exc:
        raise CollabError(f"{path}: a damaged gzip file ({exc})") from exc
    if len(content) > MAX_DECOMPRESSED_BYTES:
        raise CollabError(
            f"{path}: decompresses to more than {MAX_DECOMPRESSED_BYTES / 2**20:g} MB; "
            "not a recording collab reads"
        )
    return content


def decode_utf8(raw: bytes, path: Path) -> str:
    """UTF-8 text; a leading byte-order mark (as Windows tools write) is dropped."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        byte = raw[exc.start : exc.start + 1]
        raise CollabError(f"{path}: not a UTF-8 text file (byte {exc.start} is {byte!r})") from exc


def read_text(path: Path, what: str = "") -> str:
    """The file as UTF-8 text (see decode_utf8), whatever the locale."""
    return decode_utf8(read_bytes(path, what), path)


def parse_toml(text: str, where: str) -> dict[str, Any]:
    """A TOML document; `where` (the file) starts every error message."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CollabError(f"{where}: not valid TOML ({exc})") from exc
    except RecursionError as exc:
        raise CollabError(f"{where}: not valid TOML (arrays or tables nested too deep)") from exc
    except ValueError as exc:  # an integer of more digits than Python converts (4300)
        raise CollabError(f"{where}: not valid TOML ({exc})") from exc


def read_toml(path: Path, what: str = "") -> dict[str, Any]:
    """A TOML file (UTF-8, as TOML requires)."""
    return parse_toml(read_text(path, what), str(path))
