"""The one error type bad configs raise: a message that names the bad key."""

from __future__ import annotations

from pydantic import ValidationError


class ConfigError(ValueError):
    """A config is invalid; ``str(err)`` names the key and what is wrong with it."""


class StudyWarning(UserWarning):
    """Something about a study the user should know, that does not stop it."""


def _location(loc: tuple[int | str, ...]) -> str:
    parts: list[str] = []
    for item in loc:
        if isinstance(item, int):
            parts.append(f"[{item}]")
        elif "function-" not in str(item) and not str(item).startswith(("tuple[", "list[")):
            parts.append(("." if parts else "") + str(item))
    return "".join(parts) or "(top level)"


def from_validation_error(err: ValidationError, prefix: str = "") -> ConfigError:
    """One message from pydantic's first error, naming its key path."""
    first = err.errors()[0]
    where = _location(tuple(first["loc"]))
    if prefix:
        where = prefix if where == "(top level)" else f"{prefix}.{where}"
    kind, msg = first["type"], first["msg"]
    if kind == "extra_forbidden":
        # Keep the plugin's name that the registry added to pydantic's wording.
        msg = "unknown key" + (msg[msg.find(" (") :] if "of plugin package" in msg else "")
    elif msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    more = len(err.errors()) - 1
    suffix = f" (and {more} more error{'s' if more > 1 else ''})" if more else ""
    return ConfigError(f"{where}: {msg}{suffix}")
