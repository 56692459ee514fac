"""Old attribute names, kept for one release as deprecated aliases of the new ones."""

from __future__ import annotations

import warnings


def renamed(new: str, old: str, writable: bool = True) -> property:
    """A property ``old`` that warns (DeprecationWarning) and reads (and writes) ``new``."""

    def warn() -> None:
        warnings.warn(f"{old} is deprecated and will be removed in the next release; use {new}",
                      DeprecationWarning, stacklevel=3)

    def fget(self):
        warn()
        return getattr(self, new)

    def fset(self, value) -> None:
        warn()
        setattr(self, new, value)

    return property(fget, fset if writable else None, doc=f"Deprecated alias of ``{new}``.")
