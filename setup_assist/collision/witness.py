"""A witness configuration stored as one float array, read as ``((joint, value), ...)``.

A pair seen colliding keeps the configuration it collided in. As a tuple of ``(name, float)``
tuples that costs about 80 bytes per joint; a 500-joint chain with 40,000 colliding pairs then
held 1.6 GB of witnesses. :class:`Witness` keeps the values in one ``float64`` array (8 bytes per
joint) and the joint names in one tuple shared by every witness of a matrix, and behaves as the
tuple it replaces: iteration, indexing, ``len``, ``dict(w)``, equality and hashing.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class Witness(Sequence):
    """``((joint, value), ...)`` over shared ``names`` and a read-only ``values`` array."""

    __slots__ = ("names", "values")

    def __init__(self, names: tuple[str, ...], values: np.ndarray) -> None:
        v = np.array(values, dtype=np.float64).reshape(-1)
        if len(v) != len(names):
            raise ValueError(f"witness has {len(v)} values for {len(names)} joints")
        v.flags.writeable = False
        self.names = names
        self.values = v

    def __len__(self) -> int:
        return len(self.names)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return tuple(self)[i]
        return (self.names[i], float(self.values[i]))

    def __iter__(self):
        return zip(self.names, self.values.tolist())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Witness):
            return self.names == other.names and bool(np.array_equal(self.values, other.values))
        if isinstance(other, tuple):
            return tuple(self) == other
        return NotImplemented

    def __hash__(self) -> int:
        return hash(tuple(self))

    def __repr__(self) -> str:
        return f"Witness({tuple(self)!r})"

    def __reduce__(self):
        return (Witness, (self.names, self.values))
