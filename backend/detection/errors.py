"""The one error type of the detection library."""

from __future__ import annotations


class DetectionError(ValueError):
    """Bad input to the detector (empty, too short, non-finite, inconsistent rates...).

    The message says what is wrong and what is expected, in words a user understands.
    """
