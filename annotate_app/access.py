"""Who may use the annotation app: local by default, a login when it is served to others.

The app is single-user on 127.0.0.1. Served on any other address it needs a users file
(``RINGSIDE_APP_USERS``): one ``name:scrypt:<salt hex>:<hash hex>`` line per annotator, made
with ``ringside app-user NAME``. The logged-in name is the one the store records.
Passwords are checked on the server with ``hashlib.scrypt`` and a constant-time compare
(the standard library does this well; no extra dependency).
"""

from __future__ import annotations

import hashlib
import hmac
import ipaddress
import os
import secrets
from pathlib import Path

USERS_ENV = "RINGSIDE_APP_USERS"
ADDRESS_ENV = "RINGSIDE_APP_ADDRESS"
DEFAULT_ADDRESS = "127.0.0.1"
_SCRYPT = {"n": 2**14, "r": 8, "p": 1}


class AccessError(ValueError):
    """The app cannot be served this way; the message says why and what to do."""


def is_exposed(address: str | None) -> bool:
    """Whether a server bound to ``address`` is reachable from other machines (Streamlit
    binds every interface when no address is given)."""
    if not address:
        return True
    if address == "localhost":
        return False
    try:
        return not ipaddress.ip_address(address).is_loopback
    except ValueError:
        return True  # a host name other than localhost resolves to who knows what


def hash_password(password: str) -> str:
    salt = secrets.token_bytes(16)
    digest = hashlib.scrypt(password.encode(), salt=salt, **_SCRYPT)
    return f"scrypt:{salt.hex()}:{digest.hex()}"


class Users:
    """The users file: name -> password hash."""

    def __init__(self, path: Path, *, create: bool = False) -> None:
        self.path = Path(path)
        self.hashes: dict[str, str] = {}
        if create and not self.path.exists():
            return
        if not self.path.exists():
            raise AccessError(f"{self.path}: no such users file; create it with "
                              f"`ringside app-user NAME --users {self.path}`")
        for n, line in enumerate(self.path.read_text().splitlines(), 1):
            if not line.strip() or line.startswith("#"):
                continue
            name, _, hashed = line.partition(":")
            if not name.strip() or not hashed.startswith("scrypt:") or hashed.count(":") != 2:
                raise AccessError(f"{self.path}, line {n}: expected 'name:scrypt:<salt>:<hash>' "
                                  f"(made by `ringside app-user`)")
            self.hashes[name.strip()] = hashed

    @classmethod
    def from_env(cls) -> Users | None:
        path = os.environ.get(USERS_ENV)
        return cls(Path(path)) if path else None

    def check(self, name: str, password: str) -> bool:
        """Whether ``password`` is ``name``'s (constant time in the password)."""
        hashed = self.hashes.get(name.strip())
        if hashed is None:
            hashlib.scrypt(password.encode(), salt=b"0" * 16, **_SCRYPT)  # same time either way
            return False
        _, salt, digest = hashed.split(":")
        mine = hashlib.scrypt(password.encode(), salt=bytes.fromhex(salt), **_SCRYPT)
        return hmac.compare_digest(mine.hex(), digest)

    def add(self, name: str, password: str) -> None:
        """Add or replace ``name`` (file written atomically, readable by its owner only)."""
        if not name.strip() or ":" in name:
            raise AccessError(f"user name: expected a non-empty name without ':', got {name!r}")
        if len(password) < 8:
            raise AccessError("password: expected at least 8 characters")
        self.hashes[name.strip()] = hash_password(password)
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        fd = os.open(tmp, os.O_CREAT | os.O_WRONLY | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w") as fh:
            fh.write("".join(f"{n}:{h}\n" for n, h in sorted(self.hashes.items())))
        os.replace(tmp, self.path)


def check_serving(address: str | None) -> Users | None:
    """The users who may log in, or None for the local single-user mode; raises
    :class:`AccessError` when the app would be exposed without a login."""
    users = Users.from_env()
    if is_exposed(address) and (users is None or not users.hashes):
        shown = address or "every interface"
        raise AccessError(f"refusing to serve the annotation app on {shown} without a login: "
                          f"set {USERS_ENV} to a users file made with `ringside app-user NAME` "
                          f"(or serve on {DEFAULT_ADDRESS})")
    return users if is_exposed(address) else None
