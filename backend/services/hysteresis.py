"""Hysteresis of a health condition over the most recent windows.

A condition becomes active when the newest ``n`` windows all exceed, or at least ``m`` of
the newest ``k`` do; it becomes inactive the same way with windows that do not exceed. With
``2m > k`` and ``m + n > k`` (checked in the settings) raising and clearing can never both
hold, so between them the previous state is kept and one noisy window changes nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class HysteresisPolicy:
    """``n`` consecutive, or ``m`` of the last ``k`` windows, to raise and to clear."""

    n: int = 3
    m: int = 4
    k: int = 6


def _holds(flags: Sequence[bool], policy: HysteresisPolicy) -> bool:
    recent = list(flags[: policy.k])
    consecutive = len(recent) >= policy.n and all(recent[: policy.n])
    return consecutive or sum(recent) >= policy.m


def next_active(
    exceeded_newest_first: Sequence[bool], active: bool, policy: HysteresisPolicy
) -> bool:
    """Whether the condition is active after the windows ``exceeded_newest_first``."""
    if not active:
        return _holds(exceeded_newest_first, policy)
    return not _holds([not e for e in exceeded_newest_first], policy)
