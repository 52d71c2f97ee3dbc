"""What two versions of a sequence (a text, a list of numbers) share at their start and at their end.

Re-splitting an edited document, the one edit that turns a text into its formatted layout, and
semantic token deltas all need only this: the change lies between the common prefix and the
common suffix. Slices are compared in C, so a binary search on the length beats a loop over items.
"""

from __future__ import annotations

from collections.abc import Sequence


def common_prefix(a: Sequence, b: Sequence) -> int:
    """The length of the longest common prefix of `a` and `b`."""
    low, high = 0, min(len(a), len(b))
    while low < high:
        mid = (low + high + 1) // 2
        if a[low:mid] == b[low:mid]:
            low = mid
        else:
            high = mid - 1
    return low


def common_suffix(a: Sequence, b: Sequence, limit: int) -> int:
    """The length of the longest common suffix of `a` and `b`, at most `limit`."""
    low, high = 0, max(0, limit)
    while low < high:
        mid = (low + high + 1) // 2
        if a[len(a) - mid : len(a) - low] == b[len(b) - mid : len(b) - low]:
            low = mid
        else:
            high = mid - 1
    return low


def common_ends(a: Sequence, b: Sequence) -> tuple[int, int]:
    """(prefix, suffix): the lengths `a` and `b` share at their start and, not overlapping it, at
    their end; `a[prefix:len(a) - suffix]` is what changed into `b[prefix:len(b) - suffix]`."""
    prefix = common_prefix(a, b)
    return prefix, common_suffix(a, b, min(len(a), len(b)) - prefix)
