"""rotkit.Slerp and rotkit.RotationSpline: scipy.spatial.transform's interface and semantics.

Both are computed by C++ kernels (python/src/bind_rotation_ops.cpp) on the
Rotation's scalar-last quaternion buffer; the checks and their messages are scipy's.

* Slerp: constant angular velocity between consecutive keyframes,
  q(t) = q_k exp(alpha log(q_k^-1 q_{k+1})), alpha = (t - t_k) / (t_{k+1} - t_k),
  along the shorter arc (|log| <= pi; at exactly pi, scipy's canonical sign
  decides the direction). Times outside [t_0, t_N-1] raise ValueError.
* RotationSpline: scipy's cubic spline in rotation vectors per segment,
  q(t) = q_k exp(r_k(t)), with angular rate and acceleration continuous at the
  knots (scipy's algorithm: the knot rates solve a block-tridiagonal system,
  iterated on its quadratic term). __call__(t, order): 0 rotations, 1 angular
  rate (rad per unit time), 2 angular acceleration, both in the body frame of
  the interpolated rotation (omega with R^T dR/dt = [omega]_x), as scipy's.
  Times outside the knots extrapolate the end cubics (scipy's PPoly does).
"""

import numpy as np

from . import _rotkit


def _check_rotations(rotations):
    from ._rotation import Rotation
    if not isinstance(rotations, Rotation):
        raise TypeError("`rotations` must be a `Rotation` instance.")


class Slerp:
    """Spherical linear interpolation of rotations (scipy.spatial.transform.Slerp).

    Parameters: times (N,) strictly increasing; rotations: a Rotation of N >= 2
    rotations (1-D). Attributes as scipy's: times, timedelta, rotations (the
    first N - 1 keyframes), rotvecs (the rotation vector of each segment).
    """

    def __init__(self, times, rotations):
        _check_rotations(rotations)
        if rotations.single or rotations._quat.shape[0] <= 1:
            raise ValueError("`rotations` must be a sequence of at least 2 rotations.")
        if rotations._quat.ndim > 2:
            raise ValueError("Rotations with more than 1 leading dimension are not supported.")
        times = np.asarray(times, dtype=float)
        if times.ndim != 1:
            raise ValueError(f"Expected times to be specified in a 1 dimensional array, got {times.ndim} dimensions.")
        if times.shape[0] != rotations._quat.shape[0]:
            raise ValueError("Expected number of rotations to be equal to number of timestamps given, got "
                             f"{rotations._quat.shape[0]} rotations and {times.shape[0]} timestamps.")
        self.times = np.ascontiguousarray(times)
        self.timedelta = np.diff(self.times)
        # NaN compares False: a NaN time fails here too.
        if not np.all(self.timedelta > 0):
            raise ValueError("Times must be in strictly increasing order.")
        if not np.all(np.isfinite(self.times)):
            raise ValueError("Times must be finite.")
        keys = np.ascontiguousarray(rotations._quat)
        self._keys = keys
        self.rotations = type(rotations)._from_raw(np.ascontiguousarray(keys[:-1]), False)
        self.rotvecs = _rotkit._rotops_relative_rotvecs(keys)

    def __call__(self, times):
        """The interpolated rotations at `times` (a scalar gives a single rotation)."""
        compute_times = np.asarray(times, dtype=float)
        if compute_times.ndim > 1:
            raise ValueError("`times` must be at most 1-dimensional.")
        single_time = compute_times.ndim == 0
        compute_times = np.ascontiguousarray(np.atleast_1d(compute_times))
        inside = (compute_times >= self.times[0]) & (compute_times <= self.times[-1])  # NaN is outside
        if not np.all(inside):
            raise ValueError("Interpolation times must be within the range "
                             f"[{self.times[0]}, {self.times[-1]}], both inclusive.")
        q = _rotkit._rotops_slerp_eval(self.times, self._keys, self.rotvecs, compute_times)
        cls = type(self.rotations)
        if single_time:
            return cls._from_raw(np.ascontiguousarray(q[0]), True)
        return cls._from_raw(q, False)


class RotationSpline:
    """Rotations with continuous angular rate and acceleration (scipy.spatial.transform.RotationSpline).

    Parameters: times (N,) strictly increasing, N >= 2; rotations: a Rotation of
    N rotations. Attributes: times, rotations.
    """

    def __init__(self, times, rotations):
        _check_rotations(rotations)
        if rotations.single:
            raise ValueError("`rotations` must be a sequence of rotations.")
        if rotations._quat.ndim > 2:
            raise ValueError("Rotations with more than 1 leading dimension are not supported.")
        if rotations._quat.shape[0] <= 1:
            raise ValueError("`rotations` must contain at least 2 rotations.")
        times = np.asarray(times, dtype=float)
        if times.ndim != 1:
            raise ValueError("`times` must be 1-dimensional.")
        if len(times) != rotations._quat.shape[0]:
            raise ValueError("Expected number of rotations to be equal to number of timestamps given, got "
                             f"{rotations._quat.shape[0]} rotations and {len(times)} timestamps.")
        dt = np.diff(times)
        if not np.all(dt > 0):  # NaN fails too
            raise ValueError("Values in `times` must be in a strictly increasing order.")
        if not np.all(np.isfinite(times)):
            raise ValueError("Values in `times` must be finite.")
        self.times = np.ascontiguousarray(times)
        self.rotations = rotations
        self._keys = np.ascontiguousarray(rotations._quat)
        self._coefficients = _rotkit._rotops_spline_fit(self.times, self._keys)

    def __call__(self, times, order=0):
        """Rotations (order 0), angular rates in rad/s (1) or accelerations in rad/s^2 (2) at `times`."""
        # scipy's test, `order not in [0, 1, 2]`: 1.0 and True are order 1 there too
        if order not in (0, 1, 2):
            raise ValueError("`order` must be 0, 1 or 2.")
        t = np.asarray(times, dtype=float)
        if t.ndim > 1:
            raise ValueError("`times` must be at most 1-dimensional.")
        single_time = t.ndim == 0
        t = np.ascontiguousarray(np.atleast_1d(t))
        if not np.all(np.isfinite(t)):
            raise ValueError("`times` must be finite.")
        out = _rotkit._rotops_spline_eval(self.times, self._keys, self._coefficients, t, int(order))
        if not np.all(np.isfinite(out)):
            # only far extrapolation gets here: the end cubic overflows double precision
            bad = float(t[np.nonzero(~np.all(np.isfinite(out), axis=1))[0][0]])
            raise ValueError(f"RotationSpline: extrapolating to t = {bad} overflows double precision "
                             f"(knots span [{self.times[0]}, {self.times[-1]}]).")
        if order == 0:
            cls = type(self.rotations)
            if single_time:
                return cls._from_raw(np.ascontiguousarray(out[0]), True)
            return cls._from_raw(out, False)
        return out[0] if single_time else out
