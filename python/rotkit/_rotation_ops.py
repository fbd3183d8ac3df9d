"""Rotation.mean / reduce / create_group / align_vectors, and rotkit's extras on the class.

scipy's semantics (the current documentation, main branch), computed by the C++
kernels ``_rotkit._rotops_*`` (python/src/bind_rotation_ops.cpp: core's rotation_group.h for
reduce and create_group, estimate's vector_alignment.h for align_vectors) on the
Rotation's scalar-last quaternion buffer; argument checks here, with scipy's
messages. Beyond scipy:

* ``mean(method=..., return_statistics=True)``: every mean of
  ``rotkit.mean_methods()`` (chordal, quat-eigen, karcher, l1, nlerp, the
  robust M-estimators, their Ceres versions) with rotkit's ``MeanResult``
  (residuals, spread, covariance, uniqueness diagnosis).
* ``align_vectors_robust``: Wahba's problem with a robust loss (Ceres) and
  optionally RANSAC, through rotkit.estimate.
* ``from_file``: any rotation file rotkit reads (``rotkit.file_formats()``).
"""

import math
import warnings

import numpy as np

from . import _rotkit


def _rotation_type(obj):
    from ._rotation import Rotation
    return isinstance(obj, Rotation)


# ---------------------------------------------------------------- mean ----

def _reduction_axes(axis, shape):
    """scipy's axis rules: None (all), an int or a tuple of ints, in range, made positive and unique."""
    ndim = len(shape)
    if axis is None:
        axis = tuple(range(ndim))
    elif isinstance(axis, (int, np.integer)) and not isinstance(axis, bool):
        axis = (int(axis),)
    if not isinstance(axis, tuple) or not all(
            isinstance(a, (int, np.integer)) and not isinstance(a, bool) for a in axis):
        raise ValueError("`axis` must be None, int, or tuple of ints.")
    if axis != () and (min(axis) < -ndim or max(axis) > ndim - 1):
        raise ValueError(f"axis {axis} is out of bounds for rotation with shape {shape}.")
    return tuple(sorted({int(a) % ndim for a in axis}))


def _groups(rotation, weights, axis):
    """The rotations as (G, M, 4) groups to reduce (and weights (G, M) or None), and the output shape."""
    quat = rotation._quat
    shape = quat.shape[:-1]
    if len(shape) > 0 and shape[0] == 0:
        raise ValueError("Mean of an empty rotation set is undefined.")
    axes = _reduction_axes(axis, shape)
    w = None
    if weights is not None:
        w = np.asarray(weights, dtype=float)
        if np.any(w < 0):
            raise ValueError("`weights` must be non-negative.")
        if not np.all(np.isfinite(w)):
            raise ValueError("`weights` must be finite (no NaN or infinity).")
        try:
            w = np.broadcast_to(w, shape)
        except ValueError:
            raise ValueError("Expected `weights` to be broadcastable to rotation shape, got shape "
                             f"{w.shape} for {shape} rotations.") from None
    keep = tuple(i for i in range(len(shape)) if i not in axes)
    out_shape = tuple(shape[i] for i in keep)
    group_count = math.prod(out_shape)
    members = math.prod(shape[i] for i in axes)
    if members == 0:
        raise ValueError("Mean of an empty rotation set is undefined.")
    order = keep + axes
    q = np.ascontiguousarray(np.transpose(quat, order + (len(shape),)).reshape(group_count, members, 4))
    if w is not None:
        w = np.ascontiguousarray(np.transpose(w, order).reshape(group_count, members), dtype=float)
        empty = np.nonzero(~np.any(w > 0, axis=1))[0]
        if empty.size:
            where = "" if out_shape == () else f" (output {np.unravel_index(empty[0], out_shape)})"
            raise ValueError(f"Mean of rotations whose weights are all zero is undefined{where}.")
    return q, w, out_shape


def mean(rotation, weights=None, axis=None, *, method=None, return_statistics=False, **options):
    """Mean of the rotations (scipy's Rotation.mean), or any rotkit mean.

    Without `method`: scipy's chordal L2 mean, the rotation M minimizing
    sum w_i ||A_i - M||_F^2 over the `axis` reduced (None: all), computed as
    Markley's dominant eigenvector of sum w q q^T (the same minimizer), by
    rotkit.average's accumulator. The result's quaternion is canonical (w >= 0;
    scipy's sign is whatever its eigensolver returns).

    `method`: a name of ``rotkit.mean_methods()`` ("chordal", "quat-eigen",
    "karcher", "l1", "nlerp", "huber", "cauchy", "tls", ...); `options` go to
    ``rotkit.mean`` (scale_rad, outlier_threshold_rad, max_iterations,
    tolerance_rad, allow_degenerate). A mean that is not unique raises
    rotkit.DegenerateInput unless allow_degenerate=True.

    `return_statistics=True` returns ``(mean, statistics)``: statistics is a
    ``rotkit.MeanResult`` (residuals_rad, rms/median/max residual, scatter and
    mean covariance in rad^2 in the mean's right tangent space, iterations,
    converged, unique, eigengap, reason, robust weights and outliers) for a
    single mean, or an object ndarray of them with the mean's shape. Without
    `method` the statistics are the quat-eigen mean's (the same rotation),
    with allow_degenerate=True: like scipy's mean it is returned when not
    unique (two readings pi apart), and ``statistics.unique`` says so.
    """
    q, w, out_shape = _groups(rotation, weights, axis)
    cls = type(rotation)
    if method is None and not return_statistics:
        if options:
            raise TypeError(f"mean() got unexpected keyword arguments {sorted(options)} (they need `method=`)")
        result = _rotkit._rotops_quat_mean(q, w)
        return cls._from_raw(np.ascontiguousarray(result.reshape(out_shape + (4,))), out_shape == ())
    name = "quat-eigen" if method is None else method
    if method is None:
        # scipy's mean never refuses: a non-unique one is returned, and its statistics say so (.unique, .reason)
        options.setdefault("allow_degenerate", True)
    quats = np.empty((q.shape[0], 4))
    stats = np.empty(q.shape[0], dtype=object)
    # One rotkit.mean call per output rotation (the reduction inside is C++).
    for g in range(q.shape[0]):
        r = _rotkit.mean(q[g], method=name, weights=None if w is None else w[g], order="xyzw", **options)
        quats[g] = r.quaternion
        stats[g] = r
    result = cls._from_raw(np.ascontiguousarray(quats.reshape(out_shape + (4,))), out_shape == ())
    if not return_statistics:
        return result
    return result, (stats[0] if out_shape == () else stats.reshape(out_shape))


# -------------------------------------------------------------- reduce ----

_IDENTITY = np.array([[0.0, 0.0, 0.0, 1.0]])


def _group_quats(group, name):
    if not _rotation_type(group):
        raise TypeError(f"`{name}` must be a `Rotation` instance, got {type(group).__name__}.")
    q = np.ascontiguousarray(group._quat.reshape(-1, 4))
    if q.shape[0] == 0:
        raise ValueError(f"`{name}` must contain at least one rotation.")
    return q


def reduce(rotation, left=None, right=None, return_indices=False):
    """scipy's Rotation.reduce: q = l * p * r with l in `left`, r in `right` of the smallest magnitude.

    Brute force over every (l, r) pair (O(len(p) len(left) len(right)), in C++);
    ties go to the first pair in (l, r) order, as scipy's argmax. The indices
    (into the flattened groups; None for a group not given) have the rotation's
    shape, (1,) for a single rotation as in scipy's current code.
    """
    cls = type(rotation)
    if left is None and right is None:
        reduced = cls._from_raw(rotation._quat.copy(), rotation._single)
        return (reduced, None, None) if return_indices else reduced
    lq = _IDENTITY if left is None else _group_quats(left, "left")
    rq = _IDENTITY if right is None else _group_quats(right, "right")
    p = np.ascontiguousarray(rotation._quat.reshape(-1, 4))
    q, left_index, right_index = _rotkit._rotops_reduce(p, lq, rq)
    reduced = cls._from_raw(np.ascontiguousarray(q.reshape(rotation._quat.shape)), rotation._single)
    if not return_indices:
        return reduced
    if not rotation._single:
        left_index = left_index.reshape(rotation._quat.shape[:-1])
        right_index = right_index.reshape(rotation._quat.shape[:-1])
    return reduced, (left_index if left is not None else None), (right_index if right is not None else None)


# -------------------------------------------------------- create_group ----

def create_group(cls, group, axis="Z"):
    """scipy's Rotation.create_group: 'I' (60), 'O' (24), 'T' (12), 'Dn' (2n), 'Cn' (n) rotations."""
    if not isinstance(group, str):
        raise ValueError("`group` argument must be a string")
    permitted_axes = ["x", "y", "z", "X", "Y", "Z"]
    if axis not in permitted_axes:
        raise ValueError("`axis` must be one of " + ", ".join(permitted_axes))
    if group in ("I", "O", "T"):
        symbol, order = group, 1
    elif group[:1] in ("C", "D") and group[1:].isdigit():
        symbol, order = group[:1], int(group[1:])
    else:
        raise ValueError("`group` must be one of 'I', 'O', 'T', 'Dn', 'Cn'")
    if order < 1:
        raise ValueError("Group order must be positive")
    k = "xyz".index(axis.lower())
    if symbol in "IOT":
        # constant tables, built once (a copy per call: Rotations are mutable)
        if symbol not in _POLYHEDRAL:
            _POLYHEDRAL[symbol] = _rotkit._rotops_create_group(symbol, 1, k)
        return cls._from_raw(_POLYHEDRAL[symbol].copy(), False)
    return cls._from_raw(_rotkit._rotops_create_group(symbol, order, k), False)


_POLYHEDRAL = {}


# ------------------------------------------------------- align_vectors ----

def _vector_pairs(a, b):
    a_original = np.array(a, dtype=float)
    b_original = np.array(b, dtype=float)
    a2 = np.atleast_2d(a_original)
    b2 = np.atleast_2d(b_original)
    if a2.shape[-1] != 3:
        raise ValueError(f"Expected input `a` to have shape (3,) or (N, 3), got {a_original.shape}")
    if b2.shape[-1] != 3:
        raise ValueError(f"Expected input `b` to have shape (3,) or (N, 3), got {b_original.shape}")
    if a2.shape != b2.shape:
        raise ValueError("Expected inputs `a` and `b` to have same shapes, got "
                         f"{a_original.shape} and {b_original.shape} respectively.")
    if a2.ndim > 2:
        raise ValueError("Expected inputs `a` and `b` to have shape (3,) or (N, 3), got "
                         f"{a_original.shape} and {b_original.shape} respectively.")
    if a2.shape[0] == 0:
        raise ValueError("Expected at least one vector pair in `a` and `b`, got shape (0, 3).")
    for name, v in (("a", a2), ("b", b2)):
        if not np.all(np.isfinite(v)):
            row = int(np.nonzero(~np.all(np.isfinite(v), axis=1))[0][0])
            raise ValueError(f"Input `{name}` has a non-finite value in row {row}.")
    return np.ascontiguousarray(a2), np.ascontiguousarray(b2)


def _vector_weights(weights, n):
    if weights is None:
        return np.ones(n)
    w = np.array(weights, dtype=float)
    if w.ndim != 1:
        raise ValueError(f"Expected `weights` to be 1 dimensional, got shape {w.shape}.")
    if w.shape[0] != n:
        raise ValueError("Expected `weights` to have number of values equal to number of input vectors, got "
                         f"{w.shape[0]} values and {n} vectors.")
    if (w < 0).any():
        raise ValueError("`weights` may not contain negative values")
    if np.isnan(w).any():
        raise ValueError("`weights` may not contain NaN values")
    return np.ascontiguousarray(w)


def align_vectors(cls, a, b, weights=None, return_sensitivity=False):
    """scipy's Rotation.align_vectors: the rotation C minimizing 1/2 sum w_i |a_i - C b_i|^2.

    Returns (rotation, rssd) or (rotation, rssd, sensitivity). One pair, or
    one infinite weight: the shortest rotation aligning that pair exactly, then
    the rotation about it best aligning the others (scipy's align-constrain);
    the primary's term is left out of rssd, and a sensitivity matrix is refused.
    Otherwise Kabsch by SVD; rssd = sqrt(2 * minimum loss) with the vectors'
    lengths as implicit weights (not normalized, as scipy). A UserWarning says
    when the optimum is not (or poorly) defined (fewer than two independent directions).
    """
    a2, b2 = _vector_pairs(a, b)
    n = a2.shape[0]
    w = _vector_weights(weights, n)
    weight_is_inf = np.array([True]) if n == 1 else np.isposinf(w)
    n_inf = int(np.sum(weight_is_inf))
    if n_inf > 1:
        raise ValueError("Only one infinite weight is allowed")
    if n_inf == 1:
        if return_sensitivity:
            raise ValueError("Cannot return sensitivity matrix with an infinite weight or one vector pair")
        primary = int(np.nonzero(weight_is_inf)[0][0])
        zero_primary = bool(n > 1 or np.isposinf(w[0]))
        quat, rssd = _rotkit._rotops_align_primary(a2, b2, w, primary, zero_primary)
        return cls._from_raw(quat, True), float(rssd)
    quat, rssd, sensitivity, poorly_defined = _rotkit._rotops_align_svd(a2, b2, w)
    if poorly_defined:
        warnings.warn("Optimal rotation is not uniquely or poorly defined for the given sets of vectors.",
                      UserWarning, stacklevel=3)
    if return_sensitivity:
        return cls._from_raw(quat, True), float(rssd), sensitivity
    return cls._from_raw(quat, True), float(rssd)


def align_vectors_robust(cls, a, b, weights=None, *, loss="huber:0.1", ransac_threshold=None,
                         max_iterations=100, seed=12345):
    """Robust Wahba: the rotation C with a_i ~ C b_i (as align_vectors) under a robust loss.

    The directions are normalized (rotkit.estimate's Wahba convention); `loss`
    is one of rotkit's robust losses with its scale in radians ('none',
    'huber:S', 'cauchy:S', 'tukey:S', ...), solved by Levenberg-Marquardt
    (Ceres) from the closed form. With `ransac_threshold` (radians), RANSAC on
    the directions first (rotkit.ransac_rotation_only, `seed`), then the robust
    refinement from its answer. Returns (rotation, fit): fit is rotkit's
    FitResult (inliers, rmse, covariance 3x3 rad^2 in the right tangent space, ...).
    """
    a2, b2 = _vector_pairs(a, b)
    w = None if weights is None else _vector_weights(weights, a2.shape[0])
    if w is not None and np.isinf(w).any():
        raise ValueError("align_vectors_robust: infinite weights are not supported (use align_vectors)")
    if ransac_threshold is None:
        fit = _rotkit.ceres_fit(b2, a2, weights=w, translation=False, directions=True, loss=loss,
                                max_iterations=max_iterations)
    else:
        fit = _rotkit.ransac_rotation_only(b2, a2, threshold=ransac_threshold, seed=seed)
        fit = _rotkit.refine_rotation(b2, a2, fit, weights=w, translation=False, directions=True, loss=loss,
                                      max_iterations=max_iterations)
    q = np.asarray(fit.quaternion, dtype=float)  # w, x, y, z
    return cls._from_raw(np.ascontiguousarray(np.roll(q, -1)), True), fit


# ------------------------------------------------------------ from_file ----

def from_file(cls, path, format="csv", *, order="wxyz", return_data=False, **options):
    """The rotations of a file rotkit reads (any name of rotkit.file_formats() that reads rotations).

    `order` is the quaternion column order of formats that leave it to the
    caller (csv: "wxyz", rotkit's default, or "xyzw"); formats that fix it (TUM,
    COLMAP, g2o) use their own. The other `options` go to rotkit.read_rotations
    (representation, degrees, weights, times, graph, lenient); a bad row raises
    rotkit.ParseError "FILE:LINE: what". Returns a Rotation of shape (N,)
    (canonical quaternions, as the readers give them), or (rotation, data) with
    `return_data=True`, data being read_rotations' dict (times, weights,
    translations, lines, ids, ...; its quaternions in `order`).
    """
    data = _rotkit.read_rotations(path, format=format, order=order, **options)
    q = np.asarray(data["quaternions"], dtype=np.float64).reshape(-1, 4)
    if order == "wxyz":
        q = np.roll(q, -1, axis=1)
    rotation = cls._from_raw(np.ascontiguousarray(q), False)
    return (rotation, data) if return_data else rotation
