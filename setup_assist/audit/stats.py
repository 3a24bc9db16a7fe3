"""Statistics of a collision-free sample: how sure is "never"?"""

from __future__ import annotations


def p_upper_95(samples: int) -> float | None:
    """95 % upper bound on a collision probability after ``samples`` uniform samples with no hit.

    The exact binomial bound with zero successes: the largest ``p`` with
    ``(1 - p)**samples >= 0.05``, i.e. ``1 - 0.05**(1/samples)`` (about ``3 / samples``).

    Returns:
        The bound in ``[0, 1]``, or None for ``samples <= 0`` (nothing is known).
    """
    if samples <= 0:
        return None
    return 1.0 - 0.05 ** (1.0 / samples)
