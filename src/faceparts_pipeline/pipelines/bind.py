"""Kedro nodes over functions with some keyword arguments fixed (the avatar a per-avatar node is for)."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial, update_wrapper
from typing import Any


def bind(func: Callable[..., Any], **kwargs: Any) -> Callable[..., Any]:
    """``func`` with ``kwargs`` fixed, keeping its name and docstring (Kedro names nodes and kedro-viz shows them)."""
    return update_wrapper(partial(func, **kwargs), func)
