"""rotkit.evaluate: an estimated trajectory against a reference (APE, RPE,
KITTI drift), the evo workflow, on arrays or on files.

The computation is rotkit::estimate::evaluate_trajectory (C++); this module
reads files with rotkit.read_rotations and wraps the result. Poses are body ->
world (p_world = R p_body + p). Angles are radians, distances metres.
"""

import os
from types import SimpleNamespace

import numpy as np

from . import _rotkit

__all__ = ["evaluate", "EvaluationResult", "read_trajectory"]


# Argument checks in rotkit's rule (python/rotkit/__init__.py): a wrong type raises
# rotkit.InvalidInput naming the argument, never a TypeError.
def _type_name(value):
    return type(value).__name__


def _check_text(value, name):
    if not isinstance(value, str):
        raise _rotkit.InvalidInput(f"{name} must be a str, got {_type_name(value)}")
    return value


def _check_path(value, name):
    if not isinstance(value, (str, os.PathLike)):
        raise _rotkit.InvalidInput(f"{name} must be a path (str or os.PathLike), got {_type_name(value)}")
    path = os.fspath(value)
    if not isinstance(path, str):
        raise _rotkit.InvalidInput(f"{name} must be a text path, got {_type_name(path)}")
    return path


def _renamed(error, name):
    """The same error type with the argument's name in front (e.g. 'reference: FILE:LINE: what')."""
    return type(error)(f"{name}: {error}")


def read_trajectory(path, format="tum", times="", order="wxyz"):
    """Reads a trajectory file into a dict of arrays: ``times`` (N,) or None,
    ``positions`` (N, 3) or None, ``quaternions`` (N, 4) in ``order``.

    ``format``: tum, euroc, kitti, colmap, csv (a time column and a quaternion),
    g2o, toro. (``rotkit evaluate`` also takes the time of a COLMAP image from a
    numeric image name; here COLMAP images have no times and pair by index.) ``times``: a file of one time per line (KITTI's times.txt), for
    a format without times ("": none). A bad row raises rotkit.ParseError
    ``FILE:LINE: what``.
    """
    path = _check_path(path, "path")
    _check_text(format, "format")
    times = _check_path(times, "times")
    _check_text(order, "order")
    data = _rotkit.read_rotations(path, format=format, times=(format == "csv"), order=order)
    quaternions = data["quaternions"]
    t = np.asarray(data["times"], dtype=float)
    positions = data["translations"]
    if not np.all(np.isfinite(t)):
        if np.any(np.isfinite(t)):
            bad = int(data["lines"][np.flatnonzero(~np.isfinite(t))[0]])
            raise _rotkit.ParseError(f"{path}:{bad}: a pose without a time among poses with times")
        t = None
    if t is None and times:
        # One number per line ('#' comments), FILE:LINE for anything else.
        values = []
        try:
            f = open(times)
        except OSError as error:
            raise _rotkit.InvalidInput(f"{times}: cannot read: {error.strerror}") from None
        with f:
            for number, line in enumerate(f, 1):
                text = line.strip()
                if not text or text.startswith("#"):
                    continue
                try:
                    values.append(float(text))
                except ValueError:
                    raise _rotkit.ParseError(f"{times}:{number}: a times file has one number (seconds) per line, "
                                             f"found {text[:40]!r}") from None
        t = np.array(values, dtype=float)
        if t.shape != (len(quaternions),):
            raise _rotkit.InvalidInput(f"{times}: {t.size} times for the {len(quaternions)} poses of {path}")
    return {"times": t, "positions": positions, "quaternions": quaternions}


class EvaluationResult(SimpleNamespace):
    """What rotkit.evaluate() returns.

    Attributes: ``metric``; ``matched``, ``unmatched_reference``,
    ``unmatched_estimate``, ``associated_by_index``, ``max_time_difference``
    (s), ``reference_index`` / ``estimate_index`` (the pairs); ``alignment``
    (dict: kind, rotation 3x3, translation, scale, poses_used, rmse,
    conditioning, coplanar; the estimate is mapped as R' = R_a R,
    p' = s R_a p + t); ``rotation_offset`` (dict or None); ``statistics``
    (translation / rotation / full, each rmse, mean, median, std, min, max,
    sse, p95, count; rotation in radians; KITTI: per metre); ``errors``
    (per pose or pair: time, reference_index, estimate_index,
    reference_index_2, estimate_index_2, translation, rotation, full, length);
    ``kitti`` (dict or None); ``reference_positions`` / ``estimate_positions``
    of the matched poses after alignment; ``warnings``.
    """

    def plot(self, path, title=""):
        """Writes the trajectory overlay and the error over time to ``path``
        (PNG, atomically; needs matplotlib). ``title``: "" for the default."""
        path = _check_path(path, "path")
        _check_text(title, "title")
        from . import plot as _plot

        _plot.plot_evaluation(self, path, title=title or None)


def _as_trajectory(value, name, format, times, order):
    if isinstance(value, (str, os.PathLike)):
        try:
            return read_trajectory(value, format=format, times=times, order=order)
        except _rotkit.InvalidInput as error:
            raise _renamed(error, name) from None
    if isinstance(value, dict):
        keys = set(value)
        unknown = keys - {"times", "positions", "quaternions"}
        if unknown or "quaternions" not in keys:
            raise _rotkit.InvalidInput(
                f"{name} must be a file path or a dict with 'quaternions' (N, 4) and optional 'times' (N,) "
                f"and 'positions' (N, 3); got keys {sorted(keys)}")
        return {"times": value.get("times"), "positions": value.get("positions"),
                "quaternions": value["quaternions"]}
    if isinstance(value, (tuple, list)) and len(value) == 3:
        return {"times": value[0], "positions": value[1], "quaternions": value[2]}
    raise _rotkit.InvalidInput(
        f"{name} must be a file path, a dict of arrays or a tuple (times, positions, quaternions), "
        f"got {type(value).__name__}")


def evaluate(reference, estimate, *, format="tum", estimate_format="", times="", order="wxyz",
             max_diff=0.01, offset=0.0, align="none", align_first=0, remove_offset=False, metric="ape",
             delta=1, delta_unit="frames", pairs="all"):
    """Evaluates ``estimate`` against ``reference`` as ``rotkit evaluate`` does.

    ``reference`` and ``estimate``: a file path, a dict with ``quaternions``
    (N, 4) in ``order`` and optional ``times`` (N,) and ``positions`` (N, 3),
    or a tuple ``(times, positions, quaternions)`` (None for a part that is
    missing). Files are read in ``format`` (``estimate_format`` for the
    estimate, "" for the same); ``times`` is a file with the times of files
    that have none (KITTI's times.txt; "" for none).

    Association: nearest timestamps one to one within ``max_diff`` seconds
    after adding ``offset`` to the estimate's times (by index when neither
    has times). ``align``: none, origin, se3, sim3, rotation, on the first
    ``align_first`` pairs (0: all); ``remove_offset`` removes the constant
    body-to-sensor rotation. ``metric``: ape, rpe (``delta`` in ``delta_unit``
    frames, m or s; ``pairs`` all or disjoint) or kitti.

    Returns an EvaluationResult. Bad input raises rotkit.InvalidInput (files:
    rotkit.ParseError with FILE:LINE); a degenerate alignment raises
    rotkit.DegenerateInput.
    """
    _check_text(format, "format")
    _check_text(estimate_format, "estimate_format")
    times = _check_path(times, "times")
    _check_text(order, "order")
    if not isinstance(pairs, str) or pairs not in ("all", "disjoint"):
        raise _rotkit.InvalidInput(f"pairs must be 'all' or 'disjoint', got {pairs!r}"[:120])
    ref = _as_trajectory(reference, "reference", format, times, order)
    est = _as_trajectory(estimate, "estimate", estimate_format or format, times, order)
    raw = _rotkit._evaluate_trajectory(
        ref["times"], ref["positions"], ref["quaternions"], est["times"], est["positions"], est["quaternions"],
        order=order, max_diff=max_diff, offset=offset, align=align, align_first=align_first,
        remove_offset=remove_offset, metric=metric, delta=delta, delta_unit=delta_unit,
        all_pairs=(pairs == "all"))
    return EvaluationResult(**raw)
