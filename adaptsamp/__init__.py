"""adaptsamp: adaptive information sampling with mobile robots on BoTorch GP maps."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from adaptsamp import deprecation

deprecation.install()  # old module paths keep working, with a warning, for one release

if TYPE_CHECKING:
    from adaptsamp.session.session import Session
    from adaptsamp.study import StudyResults, load_results, run_study

__all__ = ["Session", "StudyResults", "load_results", "run_study"]


def __getattr__(name: str) -> Any:
    # Lazy, so that importing a light submodule (the registry) does not load torch.
    if name == "Session":
        from adaptsamp.session.session import Session

        return Session
    if name in __all__:
        from adaptsamp import study

        return getattr(study, name)
    raise AttributeError(f"module 'adaptsamp' has no attribute {name!r}")
