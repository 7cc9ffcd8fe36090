"""Session: one robot team's planning kept in a state file between calls (ask/tell).

session (:class:`Session`, from a study config; its state file and lock) ->
resume (the sealed snapshot it resumes from without replaying its calls).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from adaptsamp.session.session import Session

__all__ = ["Session"]


def __getattr__(name: str) -> Any:
    # Lazy, so that the light modules of this package (resume) do not load torch.
    if name == "Session":
        from adaptsamp.session.session import Session

        return Session
    raise AttributeError(f"module 'adaptsamp.session' has no attribute {name!r}")
