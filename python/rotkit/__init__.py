"""rotkit: estimating and averaging 3D rotations.

Python bindings over rotkit's C++ libraries (core, data, average, estimate, graph).

Conventions (rotkit's CONVENTIONS.md):

* Quaternions are Hamilton, scalar first: ``[w, x, y, z]`` by default. Every
  function that takes or returns quaternions has ``order="wxyz"``; pass
  ``order="xyzw"`` for scipy's order. Outputs are canonical (w >= 0).
* Active rotations ``p_world = R @ p_body``; ``compose(a, b) = a * b``;
  ``between(A, B) = A^-1 B``.
* Batches: a single item has its own shape ((4,), (3, 3), (3,)); N items add
  a leading axis ((N, 4), (N, 3, 3), (N, 3)). Point sets and directions are
  (N, 3), one row per correspondence; fits map source to target,
  ``target_i = R @ source_i (+ t)``.
* Covariances are 3x3 in rad^2, in the right tangent space: R_true = R exp(e).
* Bad input raises ``rotkit.InvalidInput`` (a ValueError) saying what and
  which row; a well-formed input whose answer is not unique raises
  ``rotkit.DegenerateInput`` (an InvalidInput); a bad row of a file raises
  ``rotkit.ParseError`` (an InvalidInput) with ``FILE:LINE: what``.
* Arguments of a wrong type raise ``rotkit.InvalidInput`` naming the argument
  (not a TypeError). Arrays must hold real numbers: integer or floating
  dtypes (any width, any memory layout) are read as float64; strings, bytes,
  datetimes, timedeltas, complex numbers, objects and booleans are refused
  (pass ``mask.astype(float)`` if 0/1 weights are meant). Flags take True or
  False only; integer options take ints, not floats.
* The means and accumulators take readings as ``rotkit average`` does: a row
  whose norm is off 1 by more than ``tolerance`` (default 1e-6; any value in
  [0, 1), the rule of every rotkit tolerance) is refused. A mean that is not unique
  (e.g. two readings pi apart) raises DegenerateInput with the reason unless
  ``allow_degenerate=True`` (then ``.unique`` and ``.reason`` say so). The
  conversion functions normalize quaternions of any norm, as scipy does.
* Results that hold one rotation (``MeanResult``, ``FitResult``) give it
  one way: ``.rotation`` is a ``rotkit.Rotation``; beside it ``.matrix``
  (3x3) and ``.quaternion``, canonical, in the order the function was called
  with (fits: wxyz), an array that can be called for another order:
  ``m.quaternion(order="xyzw")``. Their printed summary uses that order.
  (Before: ``MeanResult.rotation`` was the quaternion array and
  ``FitResult.rotation`` the matrix; read ``.quaternion`` and ``.matrix``.)
  Robust means add ``inlier_count``, ``inlier_rms_residual_rad``,
  ``inlier_max_residual_rad`` and ``inlier_scatter_covariance`` beside the
  all-reading statistics.
* The readers (``read_rotations``) take the same ``tolerance=`` as the means
  and as ``rotkit ... --tolerance``: within it a row is normalized, farther it
  is refused (or skipped with ``lenient=True``, and counted in ``skipped``).
* Finite input never gives NaN or Inf output: a result that overflows double
  precision raises InvalidInput naming the row.

* Multiple rotation averaging: ``average_graph(from_ids, to_ids,
  quaternions, information=None, weights=None, method="certified", ...)``
  takes one relative rotation R_ij = R_i^T R_j per edge (ids: any int64
  array, never floats) and returns a ``GraphResult`` (ids, quaternions,
  component, edge_residuals_rad, edge_outliers, cost, certified, lambda_min,
  covariance, ...); ``read_view_graph(path)`` gives those arrays from a g2o,
  TORO or EGs.txt file; ``graph_methods()`` lists the methods (the registry
  of ``rotkit average-graph --method``).

* Point-cloud registration: ``register(source, target, method="point-to-point",
  init=None, voxel=None, max_distance=None, loss="none", overlap=1.0,
  max_iterations=50, translation=True, threads=0)`` registers two (N, 3)
  arrays or point-cloud files (xyz, pcd, ply) without known correspondences,
  as ``rotkit register`` does (the same library call: the same answers), and
  returns a ``RegistrationResult``: ``rotation`` (a ``Rotation``, as ``FitResult``), ``matrix`` (3x3),
  ``quaternion`` (w, x, y, z), ``translation``, ``transformation`` (4x4),
  ``fitness``, ``inlier_rmse``, ``correspondences``, ``max_distance``,
  ``iterations``, ``converged``, ``covariance`` (6x6 over R exp(e), t + R d),
  ``degeneracy`` (free directions in words), ``coarse`` (global method) and
  ``warnings``; ``registration_methods()`` lists the methods,
  ``gicp_covariance_models()`` generalized ICP's covariance models (``gicp_covariance=``).

Differences from scipy.spatial.transform.Rotation: scalar-first quaternions
by default, canonical signs, Euler angles at gimbal lock reported rather
than warned about.
"""

from ._rotkit import *  # noqa: F401,F403
from ._rotkit import DegenerateInput, InvalidInput, ParseError  # noqa: F401
from ._rotkit import GraphResult, average_graph, graph_methods, read_view_graph  # noqa: F401  (rotkit::graph)
from ._rotkit import DegeneracyReport, RegistrationResult, register, registration_methods  # noqa: F401  (registration)
from ._rotkit import gicp_covariance_models  # noqa: F401  (registration)
from .evaluate import evaluate, read_trajectory  # noqa: F401,E402  (trajectory evaluation, the evo workflow)

__version__ = "@PROJECT_VERSION@"
from ._rotation import Rotation  # noqa: E402  (scipy.spatial.transform.Rotation's interface)
from ._interpolate import RotationSpline, Slerp  # noqa: E402
