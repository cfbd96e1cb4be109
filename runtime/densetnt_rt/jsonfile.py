"""Reading a user's JSON file (plain or gzip) with one-line errors that name the file."""

from __future__ import annotations

import gzip
import json
import os
from pathlib import Path
from typing import Any

from densetnt_rt.errors import InputError

GZIP_MAGIC = b"\x1f\x8b"


def read_json(path: str | os.PathLike[str], what: str = "file") -> Any:
    """The parsed document at ``path`` (gzip detected by its magic bytes); ``what`` names the file in the
    "cannot read" message ("file", "map file", ...)."""
    name = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as e:
        raise InputError(name, "", f"cannot read {what} ({e.strerror or e})") from None
    try:
        if raw[:2] == GZIP_MAGIC:
            raw = gzip.decompress(raw)
        return json.loads(raw.decode("utf-8"))
    except (OSError, EOFError, gzip.BadGzipFile) as e:
        raise InputError(name, "", f"corrupt gzip data ({e})") from None
    except UnicodeDecodeError:
        raise InputError(name, "", "not UTF-8 text") from None
    except json.JSONDecodeError as e:
        raise InputError(name, "", f"invalid JSON at line {e.lineno} column {e.colno}: {e.msg}") from None
    except RecursionError:
        raise InputError(name, "", "invalid JSON: nested too deeply") from None
