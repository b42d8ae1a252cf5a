"""API keys: parsed from the API_KEYS setting, matched in constant time; the match names the owner."""

import hashlib
import hmac

OPEN_OWNER = ""  # the owner of every job in open local mode (no API_KEYS)


class ApiKeyError(ValueError):
    """API_KEYS cannot be parsed (empty key, duplicate name or key)."""


def parse_api_keys(raw: str) -> dict[str, str]:
    """`name:key,key2,...` -> {owner name: key}; a plain key is named key-<first 12 hex of its sha256>."""
    keys: dict[str, str] = {}
    for item in filter(None, (part.strip() for part in raw.split(","))):
        name, sep, key = item.partition(":")
        if not sep:
            name, key = f"key-{hashlib.sha256(item.encode()).hexdigest()[:12]}", item
        name, key = name.strip(), key.strip()
        if not name or not key:
            raise ApiKeyError(f"API_KEYS: entry {len(keys) + 1} has an empty name or key")
        if name in keys:
            raise ApiKeyError(f"API_KEYS: the name {name!r} is used twice")
        if key in keys.values():
            raise ApiKeyError(f"API_KEYS: entry {name!r} repeats another entry's key")
        keys[name] = key
    return keys


def owner_of(keys: dict[str, str], presented: str) -> str | None:
    """The owner whose key equals `presented`, compared with every key in constant time; None if none."""
    given = presented.encode()
    owner = None
    for name, key in keys.items():
        if hmac.compare_digest(given, key.encode()):
            owner = name
    return owner
