"""rotkit.Rotation: scipy.spatial.transform.Rotation's interface over rotkit's core.

The API and semantics are those of scipy's current documentation (main
branch): scalar-last quaternions unless ``scalar_first=True``, the sign of a
quaternion kept as given (canonical only when asked), N-D arrays of rotations
with numpy broadcasting, scipy's exceptions and messages.

Storage contract (every part of the class relies on it):

* ``self._quat``: a C-contiguous float64 ndarray of shape ``self.shape + (4,)``,
  scalar LAST (x, y, z, w) as scipy stores it, unit norm, the sign exactly as
  scipy keeps it (from_quat normalizes but never flips a sign).
* ``self._single``: True for a single rotation (``self._quat.shape == (4,)``).
* ``Rotation._from_raw(quat_xyzw, single)``: builds one from a trusted array
  (already unit, already C-contiguous float64), with no check and no copy.

The operations on batches run in C++ (``_rotkit._rot_*`` in
python/src/bind_rotation.cpp) on (n, k) views of these buffers, with the GIL
released for large n; this module only checks arguments, flattens shapes and
broadcasts.

Where rotkit differs from scipy (both documented behaviours): Euler angles
and rotation vectors come from core's atan2-based formulas (full precision
near 0, pi and gimbal lock); the closest rotation of a non-orthogonal matrix
is core's SVD projection (scipy's U V^T).
"""

import functools
import re
import warnings

import numpy as np

from . import _rotkit

_GIMBAL_WARNING = ("Gimbal lock detected. Setting third angle to zero since it is not possible "
                   "to uniquely determine all angles.")


def _float_array(values):
    """values as a float64 ndarray (no copy when it already is one)."""
    return np.asarray(values, dtype=np.float64)


def _flat(array, width):
    """(..., width) as an (n, width) C-contiguous view (a copy only when strided)."""
    return np.ascontiguousarray(array).reshape(-1, width)


def _broadcast_pair(a, b, shape_a, shape_b, width_a, width_b):
    """Flattened (n, width) operands for an elementwise kernel that broadcasts
    a single element of either side, and the result shape. Shapes that
    broadcast otherwise (e.g. (5, 1) with (1, 6)) are materialized first."""
    shape = np.broadcast_shapes(shape_a, shape_b)
    size_a = int(np.prod(shape_a, dtype=np.int64))
    size_b = int(np.prod(shape_b, dtype=np.int64))
    if tuple(shape_a) == tuple(shape_b) or size_a == 1 or size_b == 1:
        return _flat(a, width_a), _flat(b, width_b), shape
    a = np.broadcast_to(a.reshape(tuple(shape_a) + (width_a,)), shape + (width_a,))
    b = np.broadcast_to(b.reshape(tuple(shape_b) + (width_b,)), shape + (width_b,))
    return _flat(a, width_a), _flat(b, width_b), shape


def _broadcastable(shape_a, shape_b):
    try:
        np.broadcast_shapes(shape_a, shape_b)
    except ValueError:
        return False
    return True


def _parse_seq(seq, exact_three):
    """(axis indices, intrinsic) of a scipy Euler sequence, with scipy's errors."""
    if not isinstance(seq, str):
        raise TypeError(f"Expected `seq` to be a string, got {type(seq).__name__}")
    num_axes = len(seq)
    if exact_three:
        if num_axes != 3:
            raise ValueError(f"Expected 3 axes, got {seq}.")
    elif num_axes < 1 or num_axes > 3:
        raise ValueError("Expected axis specification to be a non-empty "
                         f"string of up to 3 characters, got {seq}")
    intrinsic = re.match(r"^[XYZ]{1,3}$", seq) is not None
    extrinsic = re.match(r"^[xyz]{1,3}$", seq) is not None
    if not (intrinsic or extrinsic):
        raise ValueError("Expected axes from `seq` to be from ['x', 'y', "
                         f"'z'] or ['X', 'Y', 'Z'], got {seq}")
    if any(seq[i] == seq[i + 1] for i in range(num_axes - 1)):
        raise ValueError(f"Expected consecutive axes to be different, got {seq}")
    return ["xyz".index(c) for c in seq.lower()], intrinsic


def _euler_angles(angles, num_axes):
    """Angles as (n, num_axes) and the rotation shape, as scipy reads them: a
    scalar only for one axis (single); 1-D: N rotations about one axis, or one
    rotation of num_axes angles; 2-D and more: (..., num_axes)."""
    angles = _float_array(angles)
    if angles.ndim > 2:
        # scipy's N-D path (its array-API backend) and its message
        if angles.shape[-1] != num_axes:
            raise ValueError("Expected last dimension of `angles` to match number of sequence axes "
                             f"specified, got {angles.shape[-1]}.")
        return _flat(angles, num_axes), angles.shape[:-1]
    if num_axes == 1:
        if angles.ndim == 0:
            return angles.reshape(1, 1), ()
        if angles.ndim == 1:
            return angles.reshape(-1, 1), angles.shape
        if angles.shape[-1] != 1:
            raise ValueError("Expected `angles` parameter to have shape "
                             f"(N, 1), got {angles.shape}.")
        return _flat(angles, 1), angles.shape[:-1]
    if angles.ndim == 0 or angles.shape[-1] != num_axes:
        raise ValueError("Expected `angles` to be at most 2-dimensional with width equal to "
                         f"number of axes specified, got {angles.shape} for shape")
    return _flat(angles, num_axes), angles.shape[:-1]


def _davenport_order(order):
    if order in ("e", "extrinsic"):
        return True
    if order in ("i", "intrinsic"):
        return False
    raise ValueError("order should be 'e'/'extrinsic' for extrinsic sequences or 'i'/"
                     f"'intrinsic' for intrinsic sequences, got {order}")


def _unit_axes(axes):
    norms = np.linalg.norm(axes, axis=-1, keepdims=True)
    return axes / norms


def _check_random_state(seed):
    """scipy's legacy `random_state` rule: None (or numpy.random) is the global
    RandomState, an int seeds a new RandomState, a Generator or RandomState is
    used as it is."""
    if seed is None or seed is np.random:
        return np.random.mtrand._rand
    if isinstance(seed, (int, np.integer)):
        return np.random.RandomState(seed)
    if isinstance(seed, (np.random.RandomState, np.random.Generator)):
        return seed
    raise ValueError(f"'{seed}' cannot be used to seed a numpy.random.RandomState instance")


def _transition_to_rng(function):
    """scipy's SPEC-7 transition of `random(num, rng)`: `rng=` (keyword) goes
    through numpy.random.default_rng; the legacy `random_state=` keyword and a
    positional second argument keep RandomState semantics."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        as_old = "random_state" in kwargs
        as_new = "rng" in kwargs
        as_positional = len(args) >= 2
        if int(as_old) + int(as_new) + int(as_positional) > 1:
            raise TypeError("random() got multiple values for argument now known as `rng`. "
                            "Specify one of `rng` or `random_state`.")
        if as_old:
            kwargs["rng"] = _check_random_state(kwargs.pop("random_state"))
        elif as_new:
            kwargs["rng"] = np.random.default_rng(kwargs["rng"])
        elif as_positional:
            args = (args[0], _check_random_state(args[1])) + tuple(args[2:])
        else:
            kwargs["rng"] = _check_random_state(None)
        return function(*args, **kwargs)
    return wrapper


def _leading_index(indexer, ndim):
    """`indexer` (an index, slice, Ellipsis, None, array or a tuple of them)
    as an index of the (..., 4) quaternion buffer that never reaches its last
    axis: scipy's ``r[...]`` and numpy's rules on the rotation shape, with
    numpy's IndexError when it names more axes than the rotation has."""
    items = indexer if isinstance(indexer, tuple) else (indexer,)
    used = 0
    for item in items:
        if item is None or item is Ellipsis:
            continue
        if isinstance(item, np.ndarray) and item.dtype == bool:
            used += max(item.ndim, 1)
        else:
            used += 1
    if used > ndim:
        raise IndexError(f"too many indices for rotation array: the rotations are {ndim}-dimensional, "
                         f"but {used} were indexed")
    # With an Ellipsis in the index the quaternion axis is kept by an explicit
    # trailing slice (a second Ellipsis is not allowed); otherwise by one.
    tail = slice(None) if any(item is Ellipsis for item in items) else Ellipsis
    return items + (tail,)


def _shape_of(num, shape):
    if num is not None and shape is not None:
        raise ValueError("Only one of `num` or `shape` can be specified.")
    if shape is not None:
        return (int(shape),) if np.ndim(shape) == 0 else tuple(int(s) for s in shape)
    if num is not None:
        return (int(num),)
    return ()


class Rotation:
    """Rotation in 3 dimensions (scipy.spatial.transform.Rotation's interface).

    Holds a single rotation or an N-D array of them (``shape``); create one
    with the ``from_...`` methods, ``identity`` or ``random``.
    """

    __slots__ = ("_quat", "_single")

    def __init__(self, quat, normalize=True, copy=True, scalar_first=False):
        q = _float_array(quat)
        if q.ndim == 0 or q.shape[-1] != 4:
            raise ValueError(f"Expected `quat` to have shape (..., 4), got {q.shape}.")
        if normalize:
            out = _rotkit._rot_from_quat(_flat(q, 4), bool(scalar_first)).reshape(q.shape)
        else:
            if scalar_first:
                q = np.roll(q, -1, axis=-1)
            out = np.array(q, dtype=np.float64, order="C", copy=True) if copy else np.ascontiguousarray(q)
        self._quat = out
        self._single = out.ndim == 1

    @classmethod
    def _from_raw(cls, quat_xyzw, single):
        r = cls.__new__(cls)
        r._quat = quat_xyzw
        r._single = bool(single)
        return r

    @classmethod
    def _from_flat(cls, flat_xyzw, shape):
        """A Rotation of `shape` (() = single) from an (n, 4) kernel result."""
        return cls._from_raw(flat_xyzw.reshape(tuple(shape) + (4,)), len(shape) == 0)

    def _flat_quat(self):
        return self._quat.reshape(-1, 4)

    def _out(self, flat, width):
        """An (n, width...) kernel result in this rotation's shape."""
        return flat.reshape(self.shape + tuple(width))

    # ---- construction -------------------------------------------------------

    @staticmethod
    def from_quat(quat, *, scalar_first=False):
        """Initialize from quaternions ((..., 4), scalar last unless
        scalar_first; normalized, the sign kept)."""
        return Rotation(quat, normalize=True, scalar_first=scalar_first)

    @staticmethod
    def from_matrix(matrix, *, assume_valid=False):
        """Initialize from rotation matrices ((..., 3, 3)). A non-orthogonal
        matrix is replaced by its closest rotation (orthogonal Procrustes, as
        scipy); a determinant <= 0 is refused."""
        m = _float_array(matrix)
        if m.ndim < 2 or m.shape[-2:] != (3, 3):
            raise ValueError(f"Expected `matrix` to have shape (..., 3, 3), got {m.shape}")
        flat = np.ascontiguousarray(m).reshape(-1, 3, 3)
        quat, bad = _rotkit._rot_from_matrix(flat, bool(assume_valid))
        if quat is None:
            raise ValueError("Non-positive determinant (left-handed or null coordinate frame) in "
                             f"rotation matrix {bad}: {flat[bad]}.")
        return Rotation._from_flat(quat, m.shape[:-2])

    @staticmethod
    def from_rotvec(rotvec, degrees=False):
        """Initialize from rotation vectors ((..., 3), radians unless degrees)."""
        v = _float_array(rotvec)
        if v.ndim == 0 or v.shape[-1] != 3:
            raise ValueError(f"Expected `rot_vec` to have shape (..., 3), got {v.shape}")
        return Rotation._from_flat(_rotkit._rot_from_rotvec(_flat(v, 3), bool(degrees)), v.shape[:-1])

    @staticmethod
    def from_mrp(mrp):
        """Initialize from Modified Rodrigues Parameters ((..., 3))."""
        p = _float_array(mrp)
        if p.ndim == 0 or p.shape[-1] != 3:
            raise ValueError(f"Expected `mrp` to have shape (..., 3), got {p.shape}")
        return Rotation._from_flat(_rotkit._rot_from_mrp(_flat(p, 3)), p.shape[:-1])

    @staticmethod
    def from_euler(seq, angles, degrees=False):
        """Initialize from Euler angles: 1 to 3 axes, 'XYZ' intrinsic
        (upper case) or 'xyz' extrinsic (lower case)."""
        axes, intrinsic = _parse_seq(seq, exact_three=False)
        flat, shape = _euler_angles(angles, len(axes))
        return Rotation._from_flat(_rotkit._rot_from_euler(axes, intrinsic, flat, bool(degrees)), shape)

    @staticmethod
    def from_davenport(axes, order, angles, degrees=False):
        """Initialize from Davenport angles about 1 to 3 axes (consecutive
        axes orthogonal), extrinsic ('e') or intrinsic ('i')."""
        extrinsic = _davenport_order(order)
        axes = _float_array(axes)
        if axes.ndim == 0 or axes.shape[-1] != 3:
            raise ValueError("Axes must be vectors of length 3.")
        if axes.ndim == 1:
            axes = axes.reshape(1, 3)
        num_axes = axes.shape[-2]
        if num_axes < 1 or num_axes > 3:
            raise ValueError(f"Expected up to 3 axes, got {num_axes}")
        axes = _unit_axes(axes)
        dots = [np.abs(np.sum(axes[..., i, :] * axes[..., i + 1, :], axis=-1)) for i in range(num_axes - 1)]
        if any(np.any(d >= 1e-7) for d in dots):
            raise ValueError("Consecutive axes must be orthogonal.")
        angles = _float_array(angles)
        if angles.ndim >= 2 and angles.shape[-1] != num_axes:
            raise ValueError(f"Expected `angles` to match number of axes, got {angles.shape} angles "
                             f"and {axes.shape} axes.")
        if axes.ndim == 2:
            flat, shape = _euler_angles(angles, num_axes)
            axes_flat = axes.reshape(1, num_axes, 3)
        else:
            angles = np.atleast_1d(angles)
            if not _broadcastable(axes.shape[:-1], angles.shape) or angles.shape[-1] != num_axes:
                raise ValueError(f"Expected `angles` to match number of axes, got {angles.shape} angles "
                                 f"and {axes.shape} axes.")
            shape = np.broadcast_shapes(axes.shape[:-2], angles.shape[:-1])
            flat = _flat(np.broadcast_to(angles, shape + (num_axes,)), num_axes)
            axes_flat = np.ascontiguousarray(np.broadcast_to(axes, shape + (num_axes, 3))).reshape(-1, num_axes, 3)
        quat = _rotkit._rot_from_davenport(np.ascontiguousarray(axes_flat), extrinsic, flat, bool(degrees))
        return Rotation._from_flat(quat, shape)

    @staticmethod
    def identity(num=None, *, shape=None):
        """The identity rotation: single, `num` of them, or an array of `shape`."""
        shape = _shape_of(num, shape)
        quat = np.zeros(shape + (4,))
        quat[..., 3] = 1
        return Rotation._from_raw(quat, len(shape) == 0)

    @staticmethod
    @_transition_to_rng
    def random(num=None, rng=None, *, shape=None):
        """Haar-uniform random rotations: normalized standard normal 4-vectors
        drawn from `rng` (the same stream as scipy for the same generator)."""
        shape = _shape_of(num, shape)
        sample = rng.normal(size=shape + (4,))
        return Rotation(sample, normalize=True, copy=False)

    @staticmethod
    def concatenate(rotations):
        """Concatenate a sequence of Rotation objects into one (along the first axis)."""
        if isinstance(rotations, Rotation):
            return Rotation(rotations.as_quat(), normalize=False, copy=True)
        rotations = list(rotations)
        if not all(isinstance(x, Rotation) for x in rotations):
            raise TypeError("input must contain Rotation objects only")
        quats = np.concatenate([np.atleast_2d(x._quat) for x in rotations])
        return Rotation._from_raw(np.ascontiguousarray(quats), False)

    # ---- representations ------------------------------------------------------

    def as_quat(self, canonical=False, *, scalar_first=False):
        """Quaternions (..., 4), scalar last unless scalar_first; the stored
        sign unless canonical (w > 0, or the first non-zero of x, y, z > 0)."""
        if not canonical and not scalar_first:
            return self._quat.copy()
        return self._out(_rotkit._rot_as_quat(self._flat_quat(), bool(canonical), bool(scalar_first)), (4,))

    def as_matrix(self):
        """Rotation matrices (..., 3, 3)."""
        return self._out(_rotkit._rot_as_matrix(self._flat_quat()), (3, 3))

    def as_rotvec(self, degrees=False):
        """Rotation vectors (..., 3), angle in [0, pi]."""
        return self._out(_rotkit._rot_as_rotvec(self._flat_quat(), bool(degrees)), (3,))

    def as_mrp(self):
        """Modified Rodrigues Parameters (..., 3) of the rotation <= 180 degrees."""
        return self._out(_rotkit._rot_as_mrp(self._flat_quat()), (3,))

    def as_euler(self, seq, degrees=False, *, suppress_warnings=False):
        """Euler angles (..., 3) for a 3-axis sequence; at gimbal lock (second
        angle within 1e-7 rad of its singular values) the third angle is 0 and
        a UserWarning is issued unless suppress_warnings."""
        axes, intrinsic = _parse_seq(seq, exact_three=True)
        angles, locked = _rotkit._rot_as_euler(self._flat_quat(), axes, intrinsic, bool(degrees))
        if locked and not suppress_warnings:
            warnings.warn(_GIMBAL_WARNING, stacklevel=2)
        return self._out(angles, (3,))

    def as_davenport(self, axes, order, degrees=False, *, suppress_warnings=False):
        """Davenport angles (..., 3) about three axes (axis 2 orthogonal to
        axes 1 and 3); gimbal lock as in as_euler."""
        extrinsic = _davenport_order(order)
        axes = _float_array(axes)
        if axes.ndim < 2 or axes.shape[-2] != 3:
            raise ValueError(f"Expected 3 axes, got {axes.shape}.")
        if axes.shape[-1] != 3:
            raise ValueError("Axes must be vectors of length 3.")
        if not _broadcastable(axes.shape[:-2], self.shape):
            raise ValueError(f"Expected `axes` to match number of rotations, got {axes.shape} axes "
                             f"and {self._quat.shape} rotations.")
        axes = _unit_axes(axes)
        d01 = np.sum(axes[..., 0, :] * axes[..., 1, :], axis=-1)
        d12 = np.sum(axes[..., 1, :] * axes[..., 2, :], axis=-1)
        if np.any(d01 >= 1e-7) or np.any(d12 >= 1e-7):
            raise ValueError("Consecutive axes must be orthogonal.")
        if axes.ndim == 2:
            quat, axes_flat, shape = self._flat_quat(), axes.reshape(1, 3, 3), self.shape
        else:
            shape = np.broadcast_shapes(axes.shape[:-2], self.shape)
            quat = _flat(np.broadcast_to(self._quat, shape + (4,)), 4)
            axes_flat = np.broadcast_to(axes, shape + (3, 3)).reshape(-1, 3, 3)
        angles, locked = _rotkit._rot_as_davenport(quat, np.ascontiguousarray(axes_flat), extrinsic, bool(degrees))
        if locked and not suppress_warnings:
            warnings.warn(_GIMBAL_WARNING, stacklevel=2)
        return angles.reshape(tuple(shape) + (3,))

    # ---- operations -------------------------------------------------------------

    def apply(self, vectors, inverse=False):
        """Rotate vectors (..., 3) (by the inverse if inverse=True), with numpy
        broadcasting of the rotation shape against vectors.shape[:-1]."""
        v = _float_array(vectors)
        if v.ndim == 0 or v.shape[-1] != 3:
            raise ValueError(f"Expected input of shape (..., 3), got {v.shape}.")
        if not _broadcastable(self.shape, v.shape[:-1]):
            raise ValueError(f"Cannot broadcast {self._quat.shape[:-1]} rotations to "
                             f"{v.shape[:-1]} vectors.")
        q, flat_v, shape = _broadcast_pair(self._quat, v, self.shape, v.shape[:-1], 4, 3)
        return _rotkit._rot_apply(q, flat_v, bool(inverse)).reshape(tuple(shape) + (3,))

    def __mul__(self, other):
        """Composition self * other (other applied first), with broadcasting."""
        if not isinstance(other, Rotation):
            return NotImplemented
        if not _broadcastable(self.shape, other.shape):
            raise ValueError(f"Cannot broadcast {self._quat.shape[:-1]} rotations in "
                             f"first to {other._quat.shape[:-1]} rotations in second object.")
        p, q, shape = _broadcast_pair(self._quat, other._quat, self.shape, other.shape, 4, 4)
        return Rotation._from_flat(_rotkit._rot_compose(p, q), shape)

    def __pow__(self, n, modulus=None):
        """Compose with itself n times (any real n: the angle scaled by n
        about the same axis; negative n inverts first)."""
        if modulus is not None:
            raise NotImplementedError("modulus not supported")
        if isinstance(n, np.ndarray) or np.ndim(n) != 0:
            n = np.asarray(n)
            if n.shape == (1,):
                n = n[0]
            elif n.ndim != 0:
                raise ValueError("Array exponent must be a scalar")
        n = float(n)
        if n == 0:
            return Rotation.identity(shape=self.shape) if not self._single else Rotation.identity()
        if n == -1:
            return self.inv()
        if n == 1:
            return Rotation._from_raw(self._quat.copy(), self._single)
        return Rotation._from_flat(_rotkit._rot_pow(self._flat_quat(), n), self.shape)

    def inv(self):
        """The inverse rotations (conjugate quaternions, sign kept)."""
        return Rotation._from_flat(_rotkit._rot_inv(self._flat_quat()), self.shape)

    def magnitude(self):
        """Rotation angles in [0, pi] (a numpy float for a single rotation)."""
        angles = _rotkit._rot_magnitude(self._flat_quat())
        return angles[0] if self._single else angles.reshape(self.shape)

    def approx_equal(self, other, atol=None, degrees=False):
        """Whether the angle between self and other is below atol (1e-8 rad
        by default; atol in degrees if degrees=True), with broadcasting."""
        if atol is None:
            if degrees:
                warnings.warn("atol must be set to use the degrees flag, defaulting to 1e-8 radians.",
                              stacklevel=2)
            atol = 1e-8
        elif degrees:
            atol = np.deg2rad(atol)
        if not _broadcastable(self.shape, other.shape):
            raise ValueError("Expected broadcastable shapes in both rotations, got "
                             f"{self._quat.shape[:-1]} rotations in first and "
                             f"{other._quat.shape[:-1]} rotations in second object.")
        p, q, shape = _broadcast_pair(self._quat, other._quat, self.shape, other.shape, 4, 4)
        result = _rotkit._rot_approx_equal(p, q, float(atol))
        return result[0] if len(shape) == 0 else result.reshape(shape)

    # ---- container protocol ---------------------------------------------------------

    def __getitem__(self, indexer):
        """Rotation(s) at an index, slice, boolean mask or index array (of the
        first axis; a tuple indexes several axes as numpy does)."""
        if self._single:
            raise TypeError("Single rotation is not subscriptable.")
        if isinstance(indexer, np.ndarray) and indexer.dtype == bool:
            quat = self._quat[indexer]
        elif isinstance(indexer, np.ndarray) and np.issubdtype(indexer.dtype, np.integer):
            if self._quat.shape[0] == 0:
                raise IndexError("cannot do a non-empty take from an empty axes.")
            quat = np.take(self._quat, indexer, axis=0)
        else:
            quat = self._quat[_leading_index(indexer, len(self.shape))]
        quat = np.array(quat, dtype=np.float64, order="C", copy=True)
        return Rotation._from_raw(quat, quat.ndim == 1)

    def __setitem__(self, indexer, value):
        """Replace the rotation(s) at an index, slice or mask by `value`'s."""
        if self._single:
            raise TypeError("Single rotation is not subscriptable.")
        if not isinstance(value, Rotation):
            raise TypeError("value must be a Rotation object")
        self._quat[_leading_index(indexer, len(self.shape))] = value._quat

    def __len__(self):
        """Number of rotations along the first axis (TypeError for a single one)."""
        if self._single:
            raise TypeError("Single rotation has no len().")
        return self._quat.shape[0]

    def __iter__(self):
        if self._single:
            raise TypeError("Single rotation is not iterable.")
        for i in range(self._quat.shape[0]):
            q = self._quat[i].copy()
            yield Rotation._from_raw(q, q.ndim == 1)

    def __bool__(self):
        """Always True (a Rotation is truthy even when len() is 0)."""
        return True

    def __repr__(self):
        m = f"{self.as_matrix()!r}".splitlines()
        m[1:] = [" " * 21 + line for line in m[1:]]
        return "Rotation.from_matrix(" + "\n".join(m) + ")"

    def __getstate__(self):
        return (self._quat, self._single)

    def __setstate__(self, state):
        quat, single = state
        self._quat = np.array(quat, dtype=np.float64, order="C", copy=True)
        self._single = bool(single)

    @property
    def single(self):
        """Whether this instance is a single rotation."""
        return self._single

    @property
    def shape(self):
        """The shape of the array of rotations (() for a single one)."""
        return self._quat.shape[:-1]

    # ---- delegated to python/rotkit/_rotation_ops.py (mean, reduce, groups, align_vectors; rotkit's extras) ----
    def mean(self, weights=None, axis=None, *, method=None, return_statistics=False, **options):
        """Mean of the rotations (scipy's Rotation.mean), or any of rotkit's means with its statistics.

        weights: non-negative, broadcastable to the rotation shape. axis: None
        (all), an int or a tuple of ints. Without `method`: scipy's chordal L2
        mean (the rotation M minimizing sum w_i ||A_i - M||_F^2), a single
        rotation when every axis is reduced; its quaternion is canonical.

        method: a name of rotkit.mean_methods() ("chordal", "quat-eigen",
        "karcher", "l1", "nlerp", "huber", "cauchy", "tls", "huber-ceres", ...);
        `options` go to rotkit.mean (scale_rad, outlier_threshold_rad,
        max_iterations, tolerance_rad, allow_degenerate). return_statistics:
        also return rotkit.MeanResult (residuals, spread, covariance of the mean
        in rad^2 in its right tangent space, convergence, uniqueness), one per
        output rotation (an object array for an axis reduction). Raises
        ValueError for an empty set, rotkit.DegenerateInput for a rotkit mean
        that is not unique (unless allow_degenerate=True).
        """
        from . import _rotation_ops
        return _rotation_ops.mean(self, weights=weights, axis=axis, method=method,
                                  return_statistics=return_statistics, **options)

    def reduce(self, left=None, right=None, return_indices=False):
        """q = l * p * r of the smallest magnitude, l in `left`, r in `right` (scipy's reduce)."""
        from . import _rotation_ops
        return _rotation_ops.reduce(self, left=left, right=right, return_indices=return_indices)

    @classmethod
    def create_group(cls, group, axis="Z"):
        """The rotation group 'I', 'O', 'T', 'Dn' or 'Cn' (scipy's create_group)."""
        from . import _rotation_ops
        return _rotation_ops.create_group(cls, group, axis=axis)

    @classmethod
    def align_vectors(cls, a, b, weights=None, return_sensitivity=False):
        """The rotation best mapping `b` to `a`, with rssd (and the sensitivity matrix), as scipy's."""
        from . import _rotation_ops
        return _rotation_ops.align_vectors(cls, a, b, weights=weights, return_sensitivity=return_sensitivity)

    @classmethod
    def align_vectors_robust(cls, a, b, weights=None, *, loss="huber:0.1", ransac_threshold=None,
                             max_iterations=100, seed=12345):
        """The rotation C with a_i ~ C b_i (as align_vectors) under a robust loss: (rotation, rotkit.FitResult).

        loss: one of rotkit's robust losses with its scale in radians ("none",
        "huber:S", "cauchy:S", "tukey:S", ...), solved by Levenberg-Marquardt
        (Ceres) from the closed form; the directions are normalized. With
        ransac_threshold (radians): RANSAC on the directions first (seed), then
        the robust refinement. The FitResult has inliers, rmse and the covariance
        (3x3 rad^2, right tangent space).
        """
        from . import _rotation_ops
        return _rotation_ops.align_vectors_robust(cls, a, b, weights=weights, loss=loss,
                                                  ransac_threshold=ransac_threshold,
                                                  max_iterations=max_iterations, seed=seed)

    @classmethod
    def from_file(cls, path, format="csv", *, order="wxyz", return_data=False, **options):
        """The rotations of a file in any format rotkit reads (rotkit.file_formats(), rotkit.read_rotations).

        order: the quaternion columns of formats that leave it to the caller
        (csv: "wxyz" by default, or "xyzw"). options: representation, degrees,
        weights, times, graph, lenient (read_rotations'). A bad row raises
        rotkit.ParseError "FILE:LINE: what". return_data=True also returns
        read_rotations' dict (times, weights, translations, lines, ids, ...).
        """
        from . import _rotation_ops
        return _rotation_ops.from_file(cls, path, format=format, order=order, return_data=return_data, **options)
