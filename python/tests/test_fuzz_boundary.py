"""The Python array boundary, fuzzed: random shapes, dtypes, memory layouts
(Fortran order, strided, negative strides), NaN/Inf, empty and 0-d arrays,
huge and tiny values, and wrong Python types, thrown at every public function.

Each call must either return finite results of the documented shape or raise
rotkit.InvalidInput (DegenerateInput and ParseError are InvalidInputs): never
another exception type, never a crash, never NaN from the input. A numpy
Generator with a fixed seed makes every run the same cases; a failure prints
the case that broke."""

import math
import os
import tempfile
import unittest
import warnings

import numpy as np

from support import rotkit

SEED = 20261215
SEQUENCES = ("XYZ", "ZYX", "xyz", "zxz", "YXY", "zyz")


# ---- random inputs ---------------------------------------------------------

def unit_quaternions(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def rotation_matrices(rng, n):
    # Numpy alone (Gram-Schmidt by QR), so a rotkit bug cannot hide in the inputs.
    a = rng.normal(size=(n, 3, 3))
    qm, r = np.linalg.qr(a)
    qm = qm * np.sign(np.diagonal(r, axis1=1, axis2=2))[:, None, :]
    det = np.linalg.det(qm)
    qm[det < 0, :, 0] *= -1.0
    return qm


def values(rng, item, n):
    """Float64 values of shape (n, *item): mostly valid for the item kind,
    sometimes raw, scaled far from 1, zero, or with NaN/Inf."""
    shape = (n,) + item
    choice = rng.integers(10)
    if item == (4,) and choice < 5:
        v = unit_quaternions(rng, n)
    elif item == (3, 3) and choice < 5:
        v = rotation_matrices(rng, n)
    else:
        v = rng.normal(size=shape)
    regime = rng.integers(12)
    if regime == 0:
        v = v * 10.0 ** rng.choice([300, 150, 20])     # huge
    elif regime == 1:
        v = v * 10.0 ** rng.choice([-300, -160, -20])  # tiny
    elif regime == 2:
        v = np.zeros(shape)
    elif regime == 3 and v.size:
        v = v.copy()
        v.flat[rng.integers(v.size)] = rng.choice([np.nan, np.inf, -np.inf])
    elif regime == 4:
        v = np.round(v * 3)                           # integers, exact zeros
    elif regime == 5:
        v = v * (1.0 + rng.choice([1e-9, 1e-3, 1.0]))  # off unit norm
    return v


def relayout(rng, a):
    """The same values in another memory layout (or byte order), or the same array;
    a zero-stride broadcast repeats the first row."""
    kind = rng.integers(7)
    if a.ndim == 0 or kind == 0:
        return a
    if kind == 5 and a.shape[0] > 0:  # one row repeated by a zero stride
        return np.broadcast_to(a[0], a.shape)
    if kind == 6:  # big-endian bytes
        return a.astype(a.dtype.newbyteorder(">"))
    if kind == 1:
        return np.asfortranarray(a)
    if kind == 2:  # strided: every other element of a bigger buffer
        big = np.empty(tuple(2 * d for d in a.shape), dtype=a.dtype)
        view = big[tuple(slice(None, None, 2) for _ in a.shape)]
        view[...] = a
        return view
    if kind == 3:  # negative strides, values in the original order
        axis = rng.integers(a.ndim)
        flipped = np.flip(a, axis=axis).copy()
        return np.flip(flipped, axis=axis)
    return a.T.copy().T  # transposed storage


def as_dtype(rng, a):
    """A's values under a random dtype (or a Python container of them)."""
    kind = rng.integers(25)
    if kind <= 13:
        return a
    if kind == 24:  # a masked array, some entries masked
        return np.ma.array(a, mask=rng.random(a.shape) < 0.3)
    if kind == 6:
        return a.astype(np.float32)
    if kind == 7:
        with np.errstate(invalid="ignore", over="ignore"):
            return np.nan_to_num(a, posinf=0, neginf=0).clip(-1e6, 1e6).astype(rng.choice([np.int32, np.int64, np.uint8]))
    if kind == 8:
        return a.astype(np.longdouble)
    if kind == 9:
        return a.tolist()
    if kind == 10:
        return a.astype(np.complex128)
    if kind == 11:
        return a.astype(str)
    if kind == 12:
        return a.astype(object)
    if kind == 13:
        return a.astype(bool)
    if kind == 14:
        with np.errstate(invalid="ignore"):
            return np.nan_to_num(a, posinf=0, neginf=0).clip(-1e9, 1e9).astype("datetime64[s]")
    return np.float16(1.0) * a.astype(np.float16)  # float16: overflows to inf beyond 65504


WRONG_OBJECTS = (None, "abc", "1.0", b"1", {}, {"a": 1}, object(), [1, "a"], [[1, 2], [3]], 1 + 2j,
                 np.datetime64("2020-01-01"), [], ())


def array_arg(rng, item, batch=None, min_rows=0):
    """An argument meant to be of shape item or (N, *item), most of the time."""
    kind = rng.integers(30)
    if kind == 0:
        return WRONG_OBJECTS[rng.integers(len(WRONG_OBJECTS))]
    if kind == 1:  # a wrong shape
        ndim = rng.integers(0, 4)
        return rng.normal(size=tuple(rng.integers(0, 5, size=ndim)))
    if kind == 2:
        return np.float64(rng.normal())  # 0-d
    if kind == 3:
        n = 0  # empty batch
    else:
        n = batch if batch is not None else int(rng.integers(min_rows, 7))
    single = batch is None and min_rows == 0 and rng.integers(3) == 0
    v = values(rng, item, 1 if single else n)
    if single:
        v = v[0]
    return as_dtype(rng, relayout(rng, v))


def scalar_arg(rng, good):
    """An option: a good value most of the time, else a wrong type or value."""
    if rng.integers(10):
        return good
    wrong = [None, "x", [1.0], -1, 0, 2.5, True, np.nan, np.inf, np.int64(3), np.float32(0.5), 1 + 1j, 10 ** 30,
             -(10 ** 30), np.array(0.5), {}]
    return wrong[rng.integers(len(wrong))]


def order_arg(rng):
    return scalar_arg(rng, "wxyz" if rng.integers(2) else "xyzw")


def flag_arg(rng):
    return scalar_arg(rng, bool(rng.integers(2)))


# ---- what a successful call must return ------------------------------------

def safe_shape(arg):
    try:
        return np.shape(np.asarray(arg))
    except (ValueError, TypeError):
        return None


def batch_shape(arg, item):
    """(single, count) of an argument that a call accepted."""
    shape = np.shape(np.asarray(arg))
    if shape == item:
        return True, 1
    return False, shape[0]


def expect_array(test, out, shape, context):
    test.assertIsInstance(out, np.ndarray, context)
    test.assertEqual(out.shape, shape, context)
    test.assertTrue(np.isfinite(out).all(), f"non-finite output {out!r} for {context}")


def expect_rotation_result(test, r, context):
    for name in ("quaternion", "matrix"):
        if hasattr(r, name):
            v = np.asarray(getattr(r, name))
            test.assertTrue(np.isfinite(v).all(), f"{name} {v!r} not finite for {context}")


def expect_mean(test, r, count, context):
    test.assertIsInstance(r, rotkit.MeanResult, context)
    expect_array(test, r.quaternion, (4,), context)
    test.assertAlmostEqual(float(np.linalg.norm(r.quaternion)), 1.0, delta=1e-12, msg=context)
    if r.residuals_rad.size:
        expect_array(test, r.residuals_rad, (count,), context)
    for field in ("rms_residual_rad", "median_residual_rad", "max_residual_rad", "mean_covariance",
                  "scatter_covariance", "eigengap", "enclosing_radius_rad", "final_step_rad", "total_weight"):
        value = getattr(r, field)  # None where the method cannot know it, never NaN
        test.assertTrue(value is None or np.isfinite(value).all(), f"{field} = {value!r} for {context}")


def map_expectation(item_in, item_out):
    def check(test, out, args, context):
        single, n = batch_shape(args[0], item_in)
        expect_array(test, out, item_out if single else (n,) + item_out, context)
    return check


def pair_expectation(item_a, item_b, item_out, scalar=False):
    def check(test, out, args, context):
        sa, na = batch_shape(args[0], item_a)
        sb, nb = batch_shape(args[1], item_b)
        if sa and sb:
            if scalar:
                test.assertIsInstance(out, float, context)
                test.assertTrue(math.isfinite(out), context)
                return
            expect_array(test, out, item_out, context)
            return
        n = nb if sa else na
        expect_array(test, out, (n,) + item_out, context)
    return check


def interpolation_expectation(test, out, args, context):
    s0, n0 = batch_shape(args[0], (4,))
    s1, n1 = batch_shape(args[1], (4,))
    t = np.asarray(args[2])
    if s0 and s1:
        expect_array(test, out, (4,) if t.ndim == 0 else (t.size, 4), context)
    else:
        expect_array(test, out, (n1 if s0 else n0, 4), context)


def is_rotation_expectation(test, out, args, context):
    single, n = batch_shape(args[0], (3, 3))
    if single:
        test.assertIsInstance(out, bool, context)
    else:
        test.assertEqual(np.asarray(out).shape, (n,), context)


def euler_expectation(test, out, args, context):
    single, n = batch_shape(args[0], (4,))
    if isinstance(out, tuple):
        out = out[0]
    expect_array(test, out, (3,) if single else (n, 3), context)


# ---- the public functions and how to call them -----------------------------

def core_cases(rng):
    q = lambda: array_arg(rng, (4,))  # noqa: E731
    v = lambda: array_arg(rng, (3,))  # noqa: E731
    m = lambda: array_arg(rng, (3, 3))  # noqa: E731
    seq = lambda: scalar_arg(rng, SEQUENCES[rng.integers(len(SEQUENCES))])  # noqa: E731
    quat_to = {"canonical": (4,), "matrix_from_quat": (3, 3), "mrp_from_quat": (3,), "log_quat": (3,),
               "inverse": (4,)}
    vec_to_matrix = ("matrix_from_rotvec", "exp", "hat", "right_jacobian", "left_jacobian",
                     "right_jacobian_inverse", "left_jacobian_inverse")
    matrix_to = {"quat_from_matrix": (4,), "rotvec_from_matrix": (3,), "log": (3,), "vee": (3,),
                 "closest_rotation": (3, 3)}
    name = rng.choice(list(quat_to) + list(vec_to_matrix) + list(matrix_to) + [
        "rotvec_from_quat", "quat_from_rotvec", "quat_from_mrp", "exp_quat", "quat_from_euler", "matrix_from_euler",
        "euler_from_quat", "euler_from_matrix", "is_rotation", "compose", "between", "rotate", "slerp", "nlerp",
        "geodesic_distance", "chordal_distance", "quaternion_distance", "perturb_gaussian", "random_rotations"])
    f = getattr(rotkit, name)

    def call(a, **kw):
        return f(*a, **kw)
    if name in quat_to:
        return name, call, (q(),), {"order": order_arg(rng)}, map_expectation((4,), quat_to[name])
    if name in vec_to_matrix:
        return name, call, (v(),), {}, map_expectation((3,), (3, 3))
    if name in matrix_to:
        return name, call, (m(),), {}, map_expectation((3, 3), matrix_to[name])
    if name == "rotvec_from_quat":
        return name, call, (q(),), {"order": order_arg(rng), "degrees": flag_arg(rng)}, \
            map_expectation((4,), (3,))
    if name == "quat_from_rotvec":
        return name, call, (v(),), {"order": order_arg(rng), "degrees": flag_arg(rng)}, \
            map_expectation((3,), (4,))
    if name in ("quat_from_mrp", "exp_quat"):
        return name, call, (v(),), {"order": order_arg(rng)}, map_expectation((3,), (4,))
    if name == "quat_from_euler":
        return name, call, (v(), seq()), {"degrees": flag_arg(rng), "order": order_arg(rng)}, \
            map_expectation((3,), (4,))
    if name == "matrix_from_euler":
        return name, call, (v(), seq()), {"degrees": flag_arg(rng)}, map_expectation((3,), (3, 3))
    if name == "euler_from_quat":
        return name, call, (q(), seq()), {"degrees": flag_arg(rng), "order": order_arg(rng),
                                                     "return_gimbal_lock": flag_arg(rng)}, euler_expectation
    if name == "euler_from_matrix":
        return name, call, (m(), seq()), {"degrees": flag_arg(rng)}, map_expectation((3, 3), (3,))
    if name == "is_rotation":
        return name, call, (m(),), {"tolerance": scalar_arg(rng, 1e-6)}, is_rotation_expectation
    if name in ("compose", "between"):
        return name, call, (q(), q()), {"order": order_arg(rng)}, pair_expectation((4,), (4,), (4,))
    if name == "rotate":
        return name, call, (q(), v()), {"order": order_arg(rng)}, pair_expectation((4,), (3,), (3,))
    if name in ("slerp", "nlerp"):
        t = array_arg(rng, ()) if rng.integers(2) else rng.uniform(-1, 2)
        return name, call, (q(), q(), t), {"order": order_arg(rng)}, interpolation_expectation
    if name.endswith("_distance"):
        return name, call, (q(), q()), {"order": order_arg(rng)}, \
            pair_expectation((4,), (4,), (), scalar=True)
    if name == "perturb_gaussian":
        return name, call, (q(), scalar_arg(rng, float(rng.uniform(0, 1)))), \
            {"seed": scalar_arg(rng, int(rng.integers(100))), "order": order_arg(rng)}, map_expectation((4,), (4,))
    n = scalar_arg(rng, int(rng.integers(0, 5)))

    def random_check(test, out, args, context):
        expect_array(test, out, (args[0], 4), context)
    return name, call, (n,), {"seed": scalar_arg(rng, int(rng.integers(100))),
                                         "order": order_arg(rng)}, random_check


MEANS = ("chordal_mean", "quaternion_eigen_mean", "nlerp_mean", "karcher_mean", "l1_median", "robust_mean",
         "robust_mean_ceres")


def mean_cases(rng):
    name = rng.choice(MEANS + ("ChordalAccumulator", "QuaternionEigenAccumulator"))
    q = array_arg(rng, (4,), min_rows=1) if rng.integers(4) else array_arg(rng, (4,))
    shape = safe_shape(q)
    n = shape[0] if shape else 0
    weights = None if rng.integers(2) else array_arg(rng, (), batch=n)
    kwargs = {"weights": weights, "order": order_arg(rng), "tolerance": scalar_arg(rng, 1e-6)}
    if name.endswith("Accumulator"):
        cls = getattr(rotkit, name)

        def stream(a, **kw):
            acc = cls()
            allow = kw.pop("allow_degenerate")
            acc.add(*a, **kw)
            return acc.result(order=kw["order"], allow_degenerate=allow)
        kwargs["allow_degenerate"] = flag_arg(rng)

        def check(test, out, args, context):
            expect_mean(test, out, batch_shape(args[0], (4,))[1], context)
        return name, lambda a, **kw: stream(a, **kw), (q,), kwargs, check
    kwargs["allow_degenerate"] = flag_arg(rng)
    if name in ("karcher_mean", "l1_median", "robust_mean", "robust_mean_ceres"):
        kwargs["max_iterations"] = scalar_arg(rng, int(rng.integers(1, 50)))
        kwargs["tolerance_rad"] = scalar_arg(rng, 1e-10)
    if name.startswith("robust"):
        kwargs["loss"] = scalar_arg(rng, rng.choice(["huber", "cauchy", "geman-mcclure", "tls"]))
        kwargs["scale_rad"] = scalar_arg(rng, float(rng.uniform(0.01, 1)))
    f = getattr(rotkit, name)

    def check(test, out, args, context):
        expect_mean(test, out, batch_shape(args[0], (4,))[1], context)
    return name, lambda a, **kw: f(*a, **kw), (q,), kwargs, check


FITS = ("kabsch", "horn", "umeyama", "q_method", "wahba_svd", "flae", "quest", "bearing_rotation_only",
        "bearing_eigensolver", "ransac_point_cloud", "ransac_rotation_only", "ceres_fit", "refine_rotation",
        "attitude_covariance")


def fit_cases(rng):
    name = rng.choice(FITS)
    n = int(rng.integers(0, 12))
    src = array_arg(rng, (3,), batch=n)
    if rng.integers(3):  # a consistent target: the rotation of the source, and noise
        try:
            r = rotation_matrices(rng, 1)[0]
            tgt = np.asarray(src, dtype=float) @ r.T + 1e-3 * rng.normal(size=(n, 3))
            tgt = as_dtype(rng, relayout(rng, tgt))
        except (ValueError, TypeError):
            tgt = array_arg(rng, (3,), batch=n)
    else:
        tgt = array_arg(rng, (3,), batch=n)
    f = getattr(rotkit, name)
    kwargs = {}
    if name in ("kabsch", "horn", "umeyama", "q_method", "wahba_svd", "flae", "quest", "ceres_fit",
                "refine_rotation", "bearing_eigensolver") and rng.integers(2):
        kwargs["weights"] = array_arg(rng, (), batch=n)
    if name in ("kabsch", "horn", "umeyama"):
        kwargs["translation"] = flag_arg(rng)
        kwargs["degeneracy_tolerance"] = scalar_arg(rng, 1e-7)
    if name == "quest":
        kwargs["max_newton_iterations"] = scalar_arg(rng, 20)
    if name.startswith("ransac"):
        kwargs["threshold"] = scalar_arg(rng, 0.05)
        kwargs["max_iterations"] = scalar_arg(rng, 50)
        kwargs["seed"] = scalar_arg(rng, 7)
        kwargs["refine"] = flag_arg(rng)
    if name in ("ceres_fit", "refine_rotation"):
        kwargs["loss"] = scalar_arg(rng, rng.choice(["none", "huber:0.1", "cauchy:0.5"]))
        kwargs["max_iterations"] = scalar_arg(rng, 20)
        kwargs["compute_covariance"] = flag_arg(rng)
        kwargs["directions"] = flag_arg(rng)
    if name == "bearing_eigensolver":
        kwargs["initial_rotation"] = array_arg(rng, (3, 3)) if rng.integers(3) == 0 else np.eye(3)
        kwargs["restarts"] = scalar_arg(rng, 2)
    if name == "attitude_covariance":
        sig = array_arg(rng, (), batch=n)

        def check_cov(test, out, args, context):
            expect_array(test, out, (3, 3), context)
        return name, lambda a, **kw: f(*a), (src, sig), {}, check_cov
    if name == "refine_rotation":
        initial = (rotkit.kabsch(np.eye(3), np.eye(3)) if rng.integers(3) else
                   WRONG_OBJECTS[rng.integers(len(WRONG_OBJECTS))])
        args = (src, tgt, initial)
    else:
        args = (src, tgt)

    def check(test, out, args, context):
        test.assertIsInstance(out, rotkit.FitResult, context)
        expect_array(test, out.matrix, (3, 3), context)
        expect_array(test, np.asarray(out.quaternion), (4,), context)
        if out.translation is not None:
            expect_array(test, np.asarray(out.translation), (3,), context)
    return name, lambda a, **kw: f(*a, **kw), args, kwargs, check


def spline_cases(rng):
    n = int(rng.integers(0, 7))
    times = array_arg(rng, (), batch=n)
    if rng.integers(2) and n:
        times = np.cumsum(rng.uniform(0.1, 2.0, size=n)) * 10.0 ** rng.choice([0, 0, 200, -200])
    keys = array_arg(rng, (4,), batch=n)
    t = array_arg(rng, ()) if rng.integers(2) else rng.uniform(-1, 10)

    def call(a, **kw):
        spline = rotkit.CubicBSpline(a[0], a[1], **kw)
        return spline(a[2]), spline.angular_velocity(a[2], world=bool(rng.integers(2)))

    def check(test, out, args, context):
        t_arr = np.asarray(args[2])
        shape_q = (4,) if t_arr.ndim == 0 else (t_arr.size, 4)
        expect_array(test, out[0], shape_q, context)
        expect_array(test, out[1], shape_q[:-1] + (3,), context)
    return "CubicBSpline", call, (times, keys, t), {"order": order_arg(rng),
                                                     "max_iterations": scalar_arg(rng, 50)}, check


def read_cases(rng, directory):
    path = os.path.join(directory, "rows.csv")
    kwargs = {"format": scalar_arg(rng, "csv"), "order": order_arg(rng), "lenient": flag_arg(rng),
              "degrees": flag_arg(rng), "weights": flag_arg(rng)}
    target = scalar_arg(rng, path) if rng.integers(2) else WRONG_OBJECTS[rng.integers(len(WRONG_OBJECTS))]

    def check(test, out, args, context):
        test.assertIsInstance(out, dict, context)
        test.assertTrue(np.isfinite(out["quaternions"]).all(), context)
    return "read_rotations", lambda a, **kw: rotkit.read_rotations(*a, **kw), (target,), kwargs, check


def real_kind(value):
    """numpy's dtype kind of an array argument ('i', 'u', 'f' are numbers)."""
    try:
        return np.asarray(value).dtype.kind
    except (ValueError, TypeError):
        return "ragged"


def describe(value):
    a = value if isinstance(value, np.ndarray) else None
    if a is not None:
        head = np.array2string(a.ravel()[:8], precision=3)
        return f"ndarray(dtype={a.dtype}, shape={a.shape}, strides={a.strides}, first values {head})"
    return repr(value)[:200]


class FuzzedBoundary(unittest.TestCase):
    CASES = 3000

    def test_every_public_function_returns_finite_results_or_raises_invalid_input(self):
        rng = np.random.default_rng(SEED)
        with tempfile.TemporaryDirectory() as directory, warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")  # numpy's casts while building the inputs
            with open(os.path.join(directory, "rows.csv"), "w") as f:
                f.write("1,0,0,0\n0.5,0.5,0.5,0.5\n")
            families = (core_cases, core_cases, core_cases, mean_cases, mean_cases, fit_cases,
                        spline_cases, lambda r: read_cases(r, directory))
            outcomes = {"returned": 0, "refused": 0}
            failures = []
            for case in range(self.CASES):
                family = families[rng.integers(len(families))]
                name, call, args, kwargs, check = family(rng)
                context = (f"case {case}: {name}(" + ", ".join(describe(a) for a in args) +
                           "".join(f", {k}={describe(v)}" for k, v in kwargs.items()) + ")")
                try:
                    out = call(args, **kwargs)
                except rotkit.InvalidInput as e:
                    if not str(e):
                        failures.append(f"empty message for {context}")
                    outcomes["refused"] += 1
                    continue
                except Exception as e:  # noqa: BLE001 - the point of the test
                    failures.append(f"{type(e).__name__}: {e} for {context}")
                    continue
                try:
                    check(self, out, args, context)
                except AssertionError as e:
                    failures.append(str(e))
                accepted = [a for a in args if isinstance(a, (np.ndarray, list))]
                accepted += [kwargs[k] for k in ("weights", "initial_rotation") if isinstance(kwargs.get(k), (np.ndarray, list))]
                for a in accepted:
                    if np.ma.is_masked(a):
                        failures.append(f"masked entries read as values for {context}")
                    kind = real_kind(a)
                    if kind not in ("i", "u", "f"):
                        failures.append(f"dtype kind {kind!r} accepted as numbers for {context}")
                outcomes["returned"] += 1
            if failures:
                self.fail(f"{len(failures)} of {self.CASES} cases failed:\n" + "\n".join(failures[:25]))
            # Both outcomes must be exercised, or the generator has gone wrong.
            self.assertGreater(outcomes["returned"], self.CASES // 5, outcomes)
            self.assertGreater(outcomes["refused"], self.CASES // 5, outcomes)


class HugeAndTinyValues(unittest.TestCase):
    """Scale at the boundary, against closed forms (numpy only)."""

    def check_normalized(self, scales):
        for scale in scales:
            with self.subTest(scale=scale):
                np.testing.assert_allclose(rotkit.canonical(np.array([1.0, 1.0, 1.0, 1.0]) * scale),
                                           [0.5, 0.5, 0.5, 0.5], rtol=1e-15)
                q = np.array([0.0, 0.6, 0.0, 0.8])
                np.testing.assert_allclose(rotkit.matrix_from_quat(q * scale), rotkit.matrix_from_quat(q),
                                           rtol=0, atol=1e-15)

    def test_quaternions_of_any_scale_are_normalized_without_squaring(self):
        # |q|^2 underflows to 0 or overflows to inf here: normalize_quaternion rescales first.
        self.check_normalized([1e-300, 1e-200, 1e200, 1e300, 1.7e308])

    def test_quaternions_whose_squared_norm_is_subnormal(self):
        # Known problem of core's normalize_quaternion (core/include/rotkit/core/quaternion.h), not of
        # the bindings: components of 1e-160 give |q|^2 ~ 4e-320, subnormal but not 0, so it does not
        # rescale, and sqrt of the subnormal keeps ~6 digits (canonical gives 0.500003, not 0.5).
        # When core rescales whenever |q|^2 < DBL_MIN, this passes: remove the decorator.
        self.check_normalized([1e-160, 1e-155])

    def test_tiny_rotation_vectors_keep_full_precision(self):
        # exp(w) = (cos(|w|/2), sin(|w|/2) w/|w|) = (1, w/2) to double precision for |w| = 1e-300.
        w = np.array([1e-300, -3e-300, 2e-300])
        np.testing.assert_array_equal(rotkit.quat_from_rotvec(w), np.concatenate([[1.0], w / 2]))
        np.testing.assert_allclose(rotkit.rotvec_from_quat(np.concatenate([[1.0], w / 2])), w, rtol=1e-15)

    def test_huge_rotation_vectors_give_the_rotation_or_a_clear_refusal(self):
        # theta = 1e300 about x: the rotation is well defined (libm reduces 1e300 mod 2 pi exactly);
        # rotkit must give it, or refuse naming the argument: never NaN.
        theta = 1e300
        k = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
        expected = np.eye(3) + np.sin(theta) * k + (1 - np.cos(theta)) * (k @ k)
        for f in (rotkit.exp, rotkit.matrix_from_rotvec):
            with self.subTest(function=f.__name__):
                try:
                    got = f([theta, 0.0, 0.0])
                except rotkit.InvalidInput as e:
                    self.assertRegex(str(e), r"^(w|rotvec): the result is not finite")
                    continue
                np.testing.assert_allclose(got, expected, atol=1e-12)


if __name__ == "__main__":
    unittest.main()
