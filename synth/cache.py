"""The root of synth's private cache: one rule for every cache (compiled libraries, NLP records, the unit memo).

``$SYNTH_CACHE_DIR``, else ``$XDG_CACHE_HOME/synth``, else ``~/.cache/synth``. A root is used only when
it is a folder of this user that nobody else can write; a missing root is made (mode 0700) only inside
a parent folder that exists and is such a folder (the XDG default ``~/.cache`` is made in the user's own
home folder, as the XDG base-directory specification asks; no other parent is ever made). When the
root cannot be used, synth runs without a cache after one note on stderr.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import secrets
import stat
import sys
from pathlib import Path

_NOTED: list[str] = []  # the one note of this process on an unusable cache


def _note(text: str) -> None:
    """Say once per process (on stderr) that synth runs without a cache, and why."""
    if not _NOTED:
        _NOTED.append(text)
        print(f"synth: note: {text}; running without a cache", file=sys.stderr)


def _private_dir(st) -> bool:
    return stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid() and not st.st_mode & 0o022


def cache_root() -> Path | None:
    """The root of synth's private cache, or None (after one note on stderr) when it cannot be used.

    ``$SYNTH_CACHE_DIR``, else ``$XDG_CACHE_HOME/synth``, else ``~/.cache/synth``. The rule: the root is
    used when it is a folder (a link to one is followed) owned by this user that nobody else can write;
    a missing root is made, mode 0700, only when its parent folder exists and is such a folder (its
    parents are never made). Read again on every call (the environment may change).
    """
    base = os.environ.get("SYNTH_CACHE_DIR")
    try:
        if base:
            path = Path(base)
            if not path.is_absolute():  # it would put the cache in the working directory
                _note(f"SYNTH_CACHE_DIR must be an absolute path, found {base!r}")
                return None
        else:
            xdg = os.environ.get("XDG_CACHE_HOME")
            if xdg:
                path = Path(xdg) / "synth"
            else:  # the XDG default ~/.cache is made (0700) in a home folder of this user, as the spec asks
                home = Path.home()
                if not (home / ".cache").exists() and _private_dir(os.stat(home)):
                    os.makedirs(home / ".cache", mode=0o700, exist_ok=True)
                path = home / ".cache" / "synth"
        try:
            st = os.stat(path)
        except FileNotFoundError:
            try:
                parent = os.stat(path.parent)
            except OSError:
                _note(f"the cache folder {path} is missing and so is its parent folder")
                return None
            if not _private_dir(parent):
                _note(f"the cache folder {path} is missing and its parent folder is not this user's alone")
                return None
            try:
                os.mkdir(path, 0o700)
            except FileExistsError:
                pass
            st = os.stat(path)
    except (OSError, RuntimeError, ValueError) as err:  # RuntimeError: no home folder; ValueError: a NUL
        _note(f"the cache folder {base or '~/.cache/synth'} cannot be used ({err})")
        return None
    if not _private_dir(st):
        _note(f"the cache folder {path} is not a folder of this user that only this user can write")
        return None
    return path


def private_folder(parent: Path, name: str) -> Path:
    """``parent/name``, a folder made (mode 0700) if missing and checked: a real folder (not a link) of
    this user that nobody else can write. Raises OSError (after one note) when it is not."""
    path = Path(parent) / name
    try:
        try:
            os.mkdir(path, 0o700)
        except FileExistsError:
            pass
        st = os.lstat(path)
    except OSError as err:
        _note(f"{path} cannot be used ({err.strerror or err})")
        raise
    if not _private_dir(st):
        _note(f"{path} is not a folder of this user that only this user can write")
        raise PermissionError(f"{path} is not private to this user (owner and mode 0700 needed)")
    return path


def write_private(path: Path, text: str) -> None:
    """Write a cache file atomically: ``text`` into a new file of this user alone (mode 0600, never opened
    through a link) beside ``path``, renamed onto it. Raises OSError when it cannot be written."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600)
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def private_file(path: Path) -> bool:
    """True when a cache file is a regular file of this user that nobody else can write (nor its folder): the
    rule every cache read obeys."""
    try:
        for p in (path, path.parent):
            st = os.stat(p)
            if st.st_uid != os.getuid() or st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
                return False
        return stat.S_ISREG(os.stat(path).st_mode)  # not a FIFO (a read would wait) nor a folder
    except OSError:
        return False


#: The cache's secret (``<root>/seal.key``, mode 0600): the memos (the unit memo, the loop windows) are sealed
#: with it, so that a memo edited by hand, by another program or by another version of synth is not trusted.
SEAL_FILE = "seal.key"
SEAL_BYTES = 32


def _read_secret(path: Path) -> bytes | None:
    if not private_file(path) or path.stat().st_mode & 0o077:
        return None
    try:
        text = path.read_text().strip()
        return bytes.fromhex(text) if len(text) == 2 * SEAL_BYTES else None
    except (OSError, ValueError):
        return None


def cache_secret(root: Path) -> bytes | None:
    """The secret of a cache root (made on first use: random, mode 0600, never through a link), or None when
    it cannot be read or made (then nothing sealed is trusted or written)."""
    path = root / SEAL_FILE
    secret = _read_secret(path)
    if secret is not None or path.exists():
        return secret
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
    except FileExistsError:  # another process made it first
        return _read_secret(path)
    except OSError:
        return None
    with os.fdopen(fd, "w") as fh:
        fh.write(secrets.token_hex(SEAL_BYTES))
    return _read_secret(path)


def _seal(secret: bytes, data) -> str:
    body = json.dumps(data, sort_keys=True).encode()
    return hmac.new(secret, b"synth-memo\0" + body, hashlib.sha256).hexdigest()


def write_private_json(path: Path, data: dict) -> None:
    """Write a memo: ``data`` sealed with the cache's secret (:func:`cache_secret`) by :func:`write_private`.
    Raises OSError when it cannot be written (or no secret can be made)."""
    secret = cache_secret(path.parent)
    if secret is None:
        raise PermissionError(f"no usable secret beside {path}")
    write_private(path, json.dumps({"sum": _seal(secret, data), "data": data}, sort_keys=True))


def read_private_json(path: Path | None, max_bytes: int) -> dict:
    """The JSON object of a memo written by :func:`write_private_json`, or {} when there is none, it is not
    :func:`private_file`, it is larger than ``max_bytes``, it is not such a JSON object, or its seal is not the
    cache secret's (a tampered, hand-edited or foreign cache is never trusted)."""
    if path is None or not private_file(path):
        return {}
    try:
        text = path.read_text()
        if len(text) > max_bytes:
            return {}
        outer = json.loads(text)
        if not isinstance(outer, dict) or set(outer) != {"sum", "data"} or not isinstance(outer["data"], dict):
            return {}
        secret = cache_secret(path.parent)
        seal = outer["sum"]
        if secret is None or not isinstance(seal, str) or not hmac.compare_digest(_seal(secret, outer["data"]), seal):
            return {}
    except (OSError, ValueError, RecursionError):  # RecursionError: a deeply nested (tampered) file
        return {}
    return outer["data"]
