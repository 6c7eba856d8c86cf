"""Hysteresis of a health condition over the most recent windows.

An alarm becomes active when the newest ``n`` windows all exceed, or at least ``m`` of the
newest ``k`` do; it becomes inactive the same way with windows that do not exceed. With
``2m > k`` and ``m + n > k`` (checked in the settings) raising and clearing can never both
hold, so between them the previous state is kept and one noisy window changes nothing.

A warning is the early stage: it becomes active when at least ``m`` of the newest ``k``
windows are at warning or above, consecutive or not, and inactive only after ``k`` windows
in a row that are not. Sporadic evidence, as from a defect that has just begun, thus shows
as a warning before it is steady enough for an alarm.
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


@dataclass(frozen=True)
class WarningPolicy:
    """``m`` of the last ``k`` windows at warning or above to raise; ``k`` clean to clear."""

    m: int = 3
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


def next_warning(
    at_warning_newest_first: Sequence[bool], active: bool, policy: WarningPolicy
) -> bool:
    """Whether the warning is active after the windows ``at_warning_newest_first``."""
    recent = list(at_warning_newest_first[: policy.k])
    if not active:
        return sum(recent) >= policy.m
    return not (len(recent) >= policy.k and not any(recent))
