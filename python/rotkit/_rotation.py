"""rotkit.Rotation: scipy.spatial.transform.Rotation's interface over rotkit's core.

SKELETON (lead): the storage contract every part of the class relies on.

* ``self._quat``: a C-contiguous float64 ndarray of shape ``self.shape + (4,)``,
  scalar LAST (x, y, z, w) as scipy stores it, unit norm, the sign exactly as
  scipy keeps it (from_quat normalizes but never flips a sign).
* ``self._single``: True for a single rotation (``self._quat.shape == (4,)``).
* ``Rotation._from_raw(quat_xyzw, single)``: builds one from a trusted array
  (already unit, already C-contiguous float64), with no check and no copy.

The operations on batches run in C++ (``_rotkit._rot_*`` in
python/src/bind_rotation.cpp), on the numpy buffers in place with the GIL released.
"""

import numpy as np

from . import _rotkit  # noqa: F401


class Rotation:
    """Rotation in 3 dimensions (scipy.spatial.transform.Rotation's interface)."""

    __slots__ = ("_quat", "_single")

    def __init__(self, quat, normalize=True, copy=True, *, scalar_first=False):
        q = np.array(quat, dtype=np.float64, copy=True, order="C")
        if q.shape[-1:] != (4,):
            raise ValueError(f"Expected `quat` to have shape (..., 4), got {q.shape}.")
        if scalar_first:
            q = np.roll(q, -1, axis=-1)
        q /= np.linalg.norm(q, axis=-1, keepdims=True)
        self._quat = np.ascontiguousarray(q)
        self._single = q.ndim == 1

    @classmethod
    def _from_raw(cls, quat_xyzw, single):
        r = cls.__new__(cls)
        r._quat = quat_xyzw
        r._single = bool(single)
        return r

    @classmethod
    def from_quat(cls, quat, *, scalar_first=False):
        return cls(quat, scalar_first=scalar_first)

    def as_quat(self, canonical=False, *, scalar_first=False):
        q = self._quat.copy()
        if canonical:
            flip = (q[..., 3] < 0) | ((q[..., 3] == 0) & (q[..., 0] < 0))  # TODO: scipy's full rule
            q[flip] *= -1
        if scalar_first:
            q = np.roll(q, 1, axis=-1)
        return q

    @property
    def single(self):
        return self._single

    @property
    def shape(self):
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
