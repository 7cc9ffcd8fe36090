"""The options a factory documents: its docstring's ``Args:`` section, parsed."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any


def argument_docs(factory: Callable[..., Any]) -> dict[str, str]:
    """Each parameter's description from the ``Args:`` block of a Google-style docstring
    (the class's or ``__init__``'s, for a class)."""
    texts = [inspect.getdoc(factory) or ""]
    if inspect.isclass(factory):
        texts.append(inspect.getdoc(factory.__init__) or "")  # type: ignore[misc]
    docs: dict[str, str] = {}
    for text in texts:
        lines = text.splitlines()
        try:
            start = next(i for i, line in enumerate(lines) if line.strip() == "Args:")
        except StopIteration:
            continue
        name = None
        for line in lines[start + 1 :]:
            if not line.strip():
                continue
            indent = len(line) - len(line.lstrip())
            if indent == 0:
                break  # the next section
            head, sep, rest = line.strip().partition(":")
            if sep and indent <= 4 and head.replace("_", "").isalnum():
                name = head
                docs[name] = rest.strip()
            elif name is not None:
                docs[name] += " " + line.strip()
    return docs
