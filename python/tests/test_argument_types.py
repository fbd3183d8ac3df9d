"""A wrong type for any argument of any public function raises
rotkit.InvalidInput naming the argument, never pybind11's bare TypeError
("incompatible function arguments"), and never a silent reading of the value
(pybind11's own bool conversion would take degrees="no" as True).

Each function's parameters are read from its signature, so a parameter added
later without an entry here fails the coverage check."""

import inspect
import os
import re
import shutil
import tempfile
import unittest

import numpy as np

from support import rotkit

Q = rotkit.random_rotations(6, seed=3)
POINTS = np.random.default_rng(4).normal(size=(8, 3))
BEARINGS = POINTS / np.linalg.norm(POINTS, axis=1, keepdims=True)
TARGET = rotkit.rotate(Q[0], POINTS)
BEARING_TARGET = rotkit.rotate(Q[0], BEARINGS)
FIT = rotkit.kabsch(POINTS, TARGET)
_SCRATCH = tempfile.mkdtemp(prefix="rotkit_args_")
CSV = os.path.join(_SCRATCH, "rows.csv")
with open(CSV, "w") as _f:
    _f.write("1,0,0,0\n0,1,0,0\n")
TUM = os.path.join(os.path.dirname(CSV), "poses.tum")
with open(TUM, "w") as _f:
    _f.write("".join(f"{t} {t} {t * t} {np.sin(t)} 0 0 0 1\n" for t in range(6)))
XYZ = os.path.join(os.path.dirname(CSV), "cloud.xyz")
with open(XYZ, "w") as _f:
    _f.write("1 2 3\n4 5 6\n")
TRAJECTORY = {"times": np.arange(6.0), "positions": POINTS[:6], "quaternions": Q}
G2O = os.path.join(os.path.dirname(CSV), "graph.g2o")
with open(G2O, "w") as _f:
    _f.write("".join(f"EDGE_SE3:QUAT {i} {(i + 1) % 3} 0 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 4 0 0 4 0 4\n"
                     for i in range(3)))

# How each argument is typed: what a wrong value of another type is.
ARRAY, NUMBER, INTEGER, FLAG, TEXT, OBJECT = "array", "number", "integer", "flag", "text", "object"
WRONG = {
    ARRAY: [None, object(), {"x": 1}, "0.5", b"1", 1 + 2j, np.datetime64("2020-01-01"), [[1.0, 2.0], [3.0]]],
    NUMBER: [None, object(), "0.5", True, 1 + 2j, [0.5, 0.5], np.array([0.1, 0.2])],
    INTEGER: [None, object(), "3", 2.5, True, np.float64(3.0), 1 + 2j, 10 ** 40],
    FLAG: [None, object(), "no", "False", 1, 0, 0.0, [True]],
    TEXT: [None, object(), 3, b"wxyz", ["wxyz"]],
    OBJECT: [None, object(), "x", 3, np.eye(3)],
}

ORDER = ("wxyz", TEXT)
Q1 = (Q[0], ARRAY)
QN = (Q, ARRAY)
V1 = (np.array([0.1, -0.2, 0.3]), ARRAY)
M1 = (rotkit.matrix_from_quat(Q[0]), ARRAY)
WEIGHTS = (np.ones(6), ARRAY)
MEAN_OPTIONS = {"weights": WEIGHTS, "order": ORDER, "tolerance": (1e-6, NUMBER), "allow_degenerate": (False, FLAG),
                "rotation_only": (False, FLAG)}
ITERATIVE = dict(MEAN_OPTIONS, max_iterations=(50, INTEGER), tolerance_rad=(1e-12, NUMBER))
ROBUST = dict(ITERATIVE, loss=("huber", TEXT), scale_rad=(0.5, NUMBER), outlier_threshold_rad=(0.0, NUMBER))
FIT_WEIGHTS = (np.ones(8), ARRAY)
POINT_FIT = {"source": (POINTS, ARRAY), "target": (TARGET, ARRAY), "weights": FIT_WEIGHTS,
             "translation": (True, FLAG), "inverse_variances": (False, FLAG), "degeneracy_tolerance": (1e-7, NUMBER)}
WAHBA = {"source": (BEARINGS, ARRAY), "target": (BEARING_TARGET, ARRAY), "weights": FIT_WEIGHTS,
         "inverse_variances": (False, FLAG), "degeneracy_tolerance": (1e-7, NUMBER)}
REFINE = {"source": (POINTS, ARRAY), "target": (TARGET, ARRAY), "weights": FIT_WEIGHTS,
          "translation": (True, FLAG), "directions": (False, FLAG), "loss": ("huber:0.1", TEXT),
          "manifold": ("so3", TEXT), "max_iterations": (20, INTEGER), "inlier_threshold": (0.0, NUMBER),
          "compute_covariance": (True, FLAG), "inverse_variances": (False, FLAG)}
RANSAC = {"threshold": (0.05, NUMBER), "max_iterations": (50, INTEGER), "probability": (0.99, NUMBER),
          "seed": (7, INTEGER), "refine": (True, FLAG)}


def spline():
    return rotkit.CubicBSpline([0.0, 1.0, 2.0, 3.0], Q[:4])


# name -> (the callable, {parameter: (a valid value, its type)})
SIGNATURES = {
    "canonical": (rotkit.canonical, {"q": Q1, "order": ORDER}),
    "quat_from_matrix": (rotkit.quat_from_matrix, {"matrix": M1, "order": ORDER}),
    "matrix_from_quat": (rotkit.matrix_from_quat, {"q": QN, "order": ORDER}),
    "quat_from_rotvec": (rotkit.quat_from_rotvec, {"rotvec": V1, "order": ORDER, "degrees": (False, FLAG)}),
    "rotvec_from_quat": (rotkit.rotvec_from_quat, {"q": Q1, "order": ORDER, "degrees": (True, FLAG)}),
    "matrix_from_rotvec": (rotkit.matrix_from_rotvec, {"rotvec": V1}),
    "rotvec_from_matrix": (rotkit.rotvec_from_matrix, {"matrix": M1}),
    "quat_from_mrp": (rotkit.quat_from_mrp, {"mrp": V1, "order": ORDER}),
    "mrp_from_quat": (rotkit.mrp_from_quat, {"q": Q1, "order": ORDER}),
    "quat_from_euler": (rotkit.quat_from_euler, {"angles": V1, "seq": ("ZYX", TEXT), "degrees": (False, FLAG),
                                                 "order": ORDER}),
    "euler_from_quat": (rotkit.euler_from_quat, {"q": Q1, "seq": ("xyz", TEXT), "degrees": (False, FLAG),
                                                 "order": ORDER, "return_gimbal_lock": (True, FLAG)}),
    "matrix_from_euler": (rotkit.matrix_from_euler, {"angles": V1, "seq": ("ZXZ", TEXT), "degrees": (False, FLAG)}),
    "euler_from_matrix": (rotkit.euler_from_matrix, {"matrix": M1, "seq": ("YXZ", TEXT), "degrees": (True, FLAG)}),
    "exp": (rotkit.exp, {"w": V1}),
    "log": (rotkit.log, {"matrix": M1}),
    "exp_quat": (rotkit.exp_quat, {"w": V1, "order": ORDER}),
    "log_quat": (rotkit.log_quat, {"q": Q1, "order": ORDER}),
    "hat": (rotkit.hat, {"w": V1}),
    "vee": (rotkit.vee, {"matrix": M1}),
    "right_jacobian": (rotkit.right_jacobian, {"w": V1}),
    "left_jacobian": (rotkit.left_jacobian, {"w": V1}),
    "right_jacobian_inverse": (rotkit.right_jacobian_inverse, {"w": V1}),
    "left_jacobian_inverse": (rotkit.left_jacobian_inverse, {"w": V1}),
    "compose": (rotkit.compose, {"a": Q1, "b": QN, "order": ORDER}),
    "between": (rotkit.between, {"a": QN, "b": Q1, "order": ORDER}),
    "inverse": (rotkit.inverse, {"q": QN, "order": ORDER}),
    "rotate": (rotkit.rotate, {"q": Q1, "points": (POINTS, ARRAY), "order": ORDER}),
    "slerp": (rotkit.slerp, {"q0": Q1, "q1": QN, "t": (0.25, ARRAY), "order": ORDER}),
    "nlerp": (rotkit.nlerp, {"q0": Q1, "q1": Q1, "t": (np.linspace(0, 1, 4), ARRAY), "order": ORDER}),
    "geodesic_distance": (rotkit.geodesic_distance, {"a": QN, "b": QN, "order": ORDER}),
    "chordal_distance": (rotkit.chordal_distance, {"a": Q1, "b": Q1, "order": ORDER}),
    "quaternion_distance": (rotkit.quaternion_distance, {"a": QN, "b": Q1, "order": ORDER}),
    "closest_rotation": (rotkit.closest_rotation, {"matrix": (np.eye(3) * 2, ARRAY)}),
    "is_rotation": (rotkit.is_rotation, {"matrix": M1, "tolerance": (1e-6, NUMBER)}),
    "random_rotations": (rotkit.random_rotations, {"n": (3, INTEGER), "seed": (5, INTEGER), "order": ORDER}),
    "perturb_gaussian": (rotkit.perturb_gaussian, {"q": QN, "sigma_rad": (0.1, NUMBER), "seed": (5, INTEGER),
                                                   "order": ORDER}),
    "CubicBSpline": (rotkit.CubicBSpline, {"times": (np.arange(4.0), ARRAY), "keyframes": (Q[:4], ARRAY),
                                           "order": ORDER, "max_iterations": (100, INTEGER),
                                           "tolerance_rad": (1e-9, NUMBER)}),
    "CubicBSpline.__call__": (lambda **kw: spline()(**kw), {"t": (0.5, ARRAY)}),
    "CubicBSpline.value": (lambda **kw: spline().value(**kw), {"t": (np.array([0.5, 1.5]), ARRAY)}),
    "CubicBSpline.angular_velocity": (lambda **kw: spline().angular_velocity(**kw),
                                      {"t": (1.0, ARRAY), "world": (True, FLAG)}),
    "chordal_mean": (rotkit.chordal_mean, dict(MEAN_OPTIONS, quaternions=QN)),
    "quaternion_eigen_mean": (rotkit.quaternion_eigen_mean, dict(MEAN_OPTIONS, quaternions=QN)),
    "nlerp_mean": (rotkit.nlerp_mean, dict(MEAN_OPTIONS, quaternions=(Q[:1].repeat(6, 0), ARRAY))),
    "karcher_mean": (rotkit.karcher_mean, dict(ITERATIVE, quaternions=(Q[:1].repeat(6, 0), ARRAY))),
    "l1_median": (rotkit.l1_median, dict(ITERATIVE, quaternions=(Q[:1].repeat(6, 0), ARRAY))),
    "robust_mean": (rotkit.robust_mean, dict(ROBUST, quaternions=(Q[:1].repeat(6, 0), ARRAY))),
    "robust_mean_ceres": (rotkit.robust_mean_ceres, dict(ROBUST, quaternions=(Q[:1].repeat(6, 0), ARRAY))),
    "mean": (rotkit.mean, dict(ITERATIVE, quaternions=(Q[:1].repeat(6, 0), ARRAY), method=("karcher", TEXT),
                               scale_rad=(0.5, NUMBER), outlier_threshold_rad=(0.0, NUMBER))),
    "mean_methods": (rotkit.mean_methods, {}),
    "correlated_standard_error": (rotkit.correlated_standard_error,
                                  {"quaternions": (Q, ARRAY), "mean": (Q[0], ARRAY), "weights": WEIGHTS,
                                   "order": ORDER, "tolerance": (1e-6, NUMBER), "warn_ratio": (2.0, NUMBER)}),
    "ChordalAccumulator.add": (lambda **kw: rotkit.ChordalAccumulator().add(**kw),
                               {"quaternions": QN, "weights": WEIGHTS, "order": ORDER, "tolerance": (1e-6, NUMBER)}),
    "QuaternionEigenAccumulator.add": (lambda **kw: rotkit.QuaternionEigenAccumulator().add(**kw),
                                       {"quaternions": QN, "weights": WEIGHTS, "order": ORDER,
                                        "tolerance": (1e-6, NUMBER)}),
    "ChordalAccumulator.merge": (lambda **kw: rotkit.ChordalAccumulator().merge(**kw),
                                 {"other": (rotkit.ChordalAccumulator(), OBJECT)}),
    "QuaternionEigenAccumulator.merge": (lambda **kw: rotkit.QuaternionEigenAccumulator().merge(**kw),
                                         {"other": (rotkit.QuaternionEigenAccumulator(), OBJECT)}),
    "ChordalAccumulator.result": (lambda **kw: _filled(rotkit.ChordalAccumulator()).result(**kw),
                                  {"order": ORDER, "allow_degenerate": (False, FLAG)}),
    "QuaternionEigenAccumulator.result": (lambda **kw: _filled(rotkit.QuaternionEigenAccumulator()).result(**kw),
                                          {"order": ORDER, "allow_degenerate": (False, FLAG)}),
    "kabsch": (rotkit.kabsch, POINT_FIT),
    "horn": (rotkit.horn, POINT_FIT),
    "umeyama": (rotkit.umeyama, POINT_FIT),
    "q_method": (rotkit.q_method, WAHBA),
    "wahba_svd": (rotkit.wahba_svd, WAHBA),
    "flae": (rotkit.flae, WAHBA),
    "quest": (rotkit.quest, dict(WAHBA, max_newton_iterations=(20, INTEGER))),
    "attitude_covariance": (rotkit.attitude_covariance, {"source_directions": (BEARINGS, ARRAY),
                                                         "sigmas_rad": (np.full(8, 0.01), ARRAY)}),
    "bearing_rotation_only": (rotkit.bearing_rotation_only, {"source_bearings": (BEARINGS, ARRAY),
                                                             "target_bearings": (BEARING_TARGET, ARRAY)}),
    "bearing_eigensolver": (rotkit.bearing_eigensolver, {
        "source_bearings": (BEARINGS, ARRAY), "target_bearings": (BEARING_TARGET, ARRAY), "weights": FIT_WEIGHTS,
        "initial_rotation": (rotkit.matrix_from_quat(Q[0]), ARRAY), "restarts": (1, INTEGER),
        "restart_radius_rad": (0.3, NUMBER)}),
    "ransac_point_cloud": (rotkit.ransac_point_cloud, dict(RANSAC, source=(POINTS, ARRAY), target=(TARGET, ARRAY),
                                                           translation=(True, FLAG))),
    "ransac_rotation_only": (rotkit.ransac_rotation_only, dict(RANSAC, source_bearings=(BEARINGS, ARRAY),
                                                               target_bearings=(BEARING_TARGET, ARRAY))),
    "ceres_fit": (rotkit.ceres_fit, REFINE),
    "refine_rotation": (rotkit.refine_rotation, dict(REFINE, initial=(FIT, OBJECT))),
    "file_formats": (rotkit.file_formats, {}),
    "read_rotations": (rotkit.read_rotations, {
        "path": (CSV, TEXT), "format": ("csv", TEXT), "representation": ("quat", TEXT), "order": ORDER,
        "degrees": (False, FLAG), "weights": (False, FLAG), "times": (False, FLAG), "graph": ("auto", TEXT),
        "lenient": (False, FLAG), "tolerance": (1e-6, NUMBER)}),
    "registration_methods": (rotkit.registration_methods, {}),
    "gicp_covariance_models": (rotkit.gicp_covariance_models, {}),
    "read_point_cloud": (rotkit.read_point_cloud, {"path": (XYZ, TEXT), "format": ("xyz", TEXT)}),
    "read_trajectory": (rotkit.read_trajectory, {"path": (TUM, TEXT), "format": ("tum", TEXT), "times": ("", TEXT),
                                                 "order": ORDER}),
    "evaluate": (rotkit.evaluate, {
        "reference": (TRAJECTORY, OBJECT), "estimate": (TUM, OBJECT), "format": ("tum", TEXT),
        "estimate_format": ("", TEXT), "times": ("", TEXT), "order": ORDER, "max_diff": (0.01, NUMBER),
        "offset": (0.0, NUMBER), "align": ("se3", TEXT), "align_first": (0, INTEGER), "remove_offset": (False, FLAG),
        "metric": ("rpe", TEXT), "delta": (1.0, NUMBER), "delta_unit": ("frames", TEXT), "pairs": ("all", TEXT)}),
    "average_graph": (rotkit.average_graph, {
        "from_ids": (np.array([0, 1, 2]), ARRAY), "to_ids": (np.array([1, 2, 0]), ARRAY), "quaternions": (Q[:3], ARRAY),
        "information": (None, ARRAY), "weights": (np.ones(3), ARRAY), "method": ("spanning-tree", TEXT),
        "order": ORDER, "loss": (None, TEXT), "anchor": (0, INTEGER), "covariance": (False, FLAG),
        "views": (np.array([0, 1, 2]), ARRAY), "tolerance": (1e-6, NUMBER)}),
    "read_view_graph": (rotkit.read_view_graph, {"path": (G2O, TEXT), "format": ("g2o", TEXT), "order": ORDER}),
    "graph_methods": (rotkit.graph_methods, {}),
}
# Parameters whose None means "not given" (besides every function's weights).
NONE_MEANS_ABSENT = {"average_graph": {"information", "loss", "anchor", "views"}, "read_view_graph": {"format"},
                     "correlated_standard_error": {"mean"}, "read_point_cloud": {"format"}}


def _filled(accumulator):
    accumulator.add(Q[:1].repeat(3, 0))
    return accumulator


def signature_parameters(function):
    """Parameter names from pybind11's signature: 'name(a: T, b: T = d) -> R' (defaults may span lines)."""
    doc = function.__doc__ or ""
    if ") -> " not in doc:
        if inspect.isfunction(function):  # written in Python (rotkit/evaluate.py): its own signature
            return list(inspect.signature(function).parameters)
        return []
    inside = doc[doc.index("(") + 1:doc.index(") -> ")]
    return [n for n in re.findall(r"(?:^|, )(\w+): ", inside) if n != "self"]


# Drop-ins for scipy.spatial.transform (issue 11): they follow scipy's
# documented exceptions (TypeError/ValueError with scipy's messages), not
# rotkit's InvalidInput rule for wrong argument types.
SCIPY_INTERFACE = {"Rotation", "Slerp", "RotationSpline"}
# Arguments of several types by design (source/target: an (N, 3) array or a
# path; voxel: a size or a list of sizes), which this table's one-kind-per-
# argument rule cannot state: their wrong types are tested in test_register.py
# (BadInput).
OWN_ARGUMENT_TESTS = {"register"}


def public_callables():
    """Every public function and method of the rotkit module, by name."""
    out = {}
    for name in dir(rotkit):
        if name.startswith("_"):
            continue
        obj = getattr(rotkit, name)
        if name in SCIPY_INTERFACE:
            continue  # scipy's exceptions and messages, tested in test_rotation*.py
        if name in OWN_ARGUMENT_TESTS:
            continue
        if isinstance(obj, type):
            if issubclass(obj, BaseException):
                continue
            for method in ("__init__", "__call__") + tuple(m for m in vars(obj) if not m.startswith("_")):
                member = vars(obj).get(method)
                if member is None or isinstance(member, property) or not callable(member):
                    continue
                if method == "__init__" and not signature_parameters(member):
                    continue  # no constructor (results) or one without arguments (accumulators)
                key = name if method == "__init__" else f"{name}.{method}"
                out[key] = member
        elif callable(obj):
            out[name] = obj
    return out


class EveryArgumentOfEveryFunction(unittest.TestCase):
    def test_the_table_covers_every_public_function_and_parameter(self):
        for name, member in public_callables().items():
            with self.subTest(function=name):
                self.assertIn(name, SIGNATURES, "add the function to SIGNATURES")
                self.assertEqual(sorted(signature_parameters(member)), sorted(SIGNATURES[name][1]))

    def test_the_valid_calls_succeed(self):
        for name, (call, params) in SIGNATURES.items():
            with self.subTest(function=name):
                call(**{k: v for k, (v, _) in params.items()})

    def test_a_wrong_type_raises_invalid_input_naming_the_argument(self):
        for name, (call, params) in SIGNATURES.items():
            valid = {k: v for k, (v, _) in params.items()}
            for parameter, (_, kind) in params.items():
                for wrong in WRONG[kind]:
                    if wrong is None and (parameter == "weights" or parameter in NONE_MEANS_ABSENT.get(name, ())):
                        continue  # None: no weights (no information, no loss, ...)
                    with self.subTest(function=name, parameter=parameter, wrong=repr(wrong)[:40]):
                        with self.assertRaises(rotkit.InvalidInput) as raised:
                            call(**dict(valid, **{parameter: wrong}))
                        self.assertRegex(str(raised.exception), rf"(^|\b){parameter}\b")

    def test_a_wrong_type_is_not_a_type_error(self):
        # The documented exception is the only one: InvalidInput is a ValueError, not a TypeError,
        # so that `except TypeError` code written for pybind11's message does not swallow it silently.
        with self.assertRaises(rotkit.InvalidInput) as raised:
            rotkit.canonical([1, 0, 0, 0], order=None)
        self.assertNotIsInstance(raised.exception, TypeError)
        self.assertEqual(str(raised.exception), "order must be a str, got NoneType")

    def test_options_are_checked_even_when_the_batch_is_empty(self):
        empty_q, empty_v = np.zeros((0, 4)), np.zeros((0, 3))
        cases = [
            (lambda: rotkit.quat_from_euler(empty_v, "XYZ", degrees="yes"), "degrees"),
            (lambda: rotkit.matrix_from_euler(empty_v, "XYZ", degrees=None), "degrees"),
            (lambda: rotkit.euler_from_quat(empty_q, "XYZ", return_gimbal_lock="no"), "return_gimbal_lock"),
            (lambda: rotkit.euler_from_matrix(np.zeros((0, 3, 3)), 7), "seq"),
            (lambda: rotkit.rotvec_from_quat(empty_q, degrees=1), "degrees"),
            (lambda: rotkit.canonical(empty_q, order=b"wxyz"), "order"),
            (lambda: rotkit.perturb_gaussian(empty_q, "0.1"), "sigma_rad"),
            (lambda: rotkit.ChordalAccumulator().add(empty_q, tolerance="1e-6"), "tolerance"),
            (lambda: rotkit.QuaternionEigenAccumulator().add(empty_q, order=None), "order"),
        ]
        for call, parameter in cases:
            with self.subTest(parameter=parameter):
                with self.assertRaisesRegex(rotkit.InvalidInput, rf"^{parameter} must be"):
                    call()

    def test_flags_take_true_and_false_only(self):
        q = np.array([0.0, 1.0, 0.0, 0.0])  # pi about x
        self.assertAlmostEqual(rotkit.rotvec_from_quat(q, degrees=np.bool_(True))[0], 180.0, delta=1e-12)
        self.assertAlmostEqual(rotkit.rotvec_from_quat(q, degrees=False)[0], np.pi, delta=1e-15)
        with self.assertRaisesRegex(rotkit.InvalidInput, "^degrees must be True or False, got str"):
            rotkit.rotvec_from_quat(q, degrees="no")

    def test_integers_are_checked_for_range(self):
        cases = [
            (lambda: rotkit.random_rotations(-1), "^n must be >= 0"),
            (lambda: rotkit.random_rotations(2, seed=-1), r"^seed must be an integer in \[0, 18446744073709551615\]"),
            (lambda: rotkit.random_rotations(2, seed=2 ** 64), r"^seed must be an integer in \[0,"),
            (lambda: rotkit.ransac_point_cloud(POINTS, TARGET, seed=2 ** 32), r"^seed must be an integer in \[0, 4294967295\]"),
            (lambda: rotkit.karcher_mean(Q, max_iterations=2 ** 31), r"^max_iterations must be an integer in \[1, 2147483647\]"),
            (lambda: rotkit.karcher_mean(Q, max_iterations=0), r"^max_iterations must be an integer in \[1,"),
        ]
        for call, pattern in cases:
            with self.subTest(pattern=pattern):
                with self.assertRaisesRegex(rotkit.InvalidInput, pattern):
                    call()
        # The largest seed is a seed.
        self.assertEqual(rotkit.random_rotations(1, seed=2 ** 64 - 1).shape, (1, 4))

    def test_paths_may_be_path_objects(self):
        import pathlib
        a = rotkit.read_rotations(CSV)
        b = rotkit.read_rotations(pathlib.Path(CSV))
        np.testing.assert_array_equal(a["quaternions"], b["quaternions"])

    def test_ragged_lists_are_refused(self):
        with self.assertRaisesRegex(rotkit.InvalidInput, r"^q must be an array of numbers, got list \(numpy: "):
            rotkit.canonical([[1, 0, 0, 0], [1, 0, 0]])


def tearDownModule():
    shutil.rmtree(_SCRATCH, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
