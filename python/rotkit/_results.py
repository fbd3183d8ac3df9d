"""One meaning of ``.rotation`` across rotkit's result types.

Every result that holds one rotation (``MeanResult``, ``FitResult``) has

* ``.rotation``: a :class:`rotkit.Rotation` (scipy's interface), the same
  object whatever the function was;
* ``.matrix``: the 3x3 rotation matrix (``target = R @ source``);
* ``.quaternion``: the canonical quaternion (w >= 0) as an array in the
  result's order (the ``order=`` the function was called with; fits:
  ``wxyz``), which can also be called for another order:
  ``m.quaternion(order="xyzw")``.

The bindings (python/src) build these through :func:`quaternion_array` and
:func:`rotation_from_quaternion` so that the types live in one place.
"""

import numpy as np

_ORDERS = ("wxyz", "xyzw")


class QuaternionArray(np.ndarray):
    """A (4,) quaternion array that remembers its component order; calling it
    gives the quaternion in another order (``q(order="xyzw")``) as a plain
    array. Everything else is the ndarray it is, so that code reading the
    old ``.quaternion`` array keeps working."""

    def __new__(cls, values, order):
        obj = np.array(values, dtype=float).view(cls)
        obj.order = order
        obj.flags.writeable = False  # a result is read-only
        return obj

    def __array_finalize__(self, obj):
        self.order = getattr(obj, "order", "wxyz")

    def __call__(self, order=None):
        if order is None:
            order = self.order
        if order not in _ORDERS:
            from ._rotkit import InvalidInput
            raise InvalidInput(f"order must be 'wxyz' or 'xyzw', got {order!r}")
        q = np.array(self, dtype=float)  # a plain, writable copy
        if order == self.order:
            return q
        return q[[1, 2, 3, 0]] if self.order == "wxyz" else q[[3, 0, 1, 2]]

    def __reduce__(self):
        # Pickled as the plain array and its order (not the ndarray subclass state).
        return (QuaternionArray, (np.array(self, dtype=float), self.order))


def quaternion_array(values, order):
    return QuaternionArray(values, order)


def rotation_from_quaternion(values, order):
    from ._rotation import Rotation
    q = np.array(values, dtype=float)
    return Rotation.from_quat(q, scalar_first=(order == "wxyz"))


def format_quaternion(values, order):
    """The quaternion as the results print it: shortest round-trip numbers, its order named."""
    return "[" + ", ".join(repr(float(v)) for v in values) + "] " + order
