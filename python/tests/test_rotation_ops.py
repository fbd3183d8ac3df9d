"""rotkit.Rotation.mean / reduce / create_group / align_vectors and rotkit's extras
(mean(method=...), align_vectors_robust, from_file).

References: scipy 1.10 where it already behaves as scipy's current documentation
says (1-D mean, reduce, create_group, align_vectors of >= 2 pairs with finite
weights); otherwise independent ones: brute force over groups, closed forms,
the limit of a large finite weight, a dense scan of the constrained angle.
Only the storage contract of Rotation is used here (from_quat / as_quat /
_quat), so these tests do not depend on the rest of the class.
"""

import os
import tempfile
import unittest
import warnings

from support import HAVE_SCIPY, needs_scipy, np, rotkit
from xyzw_support import angle_between, quat_multiply, random_quats

from rotkit import Rotation

if HAVE_SCIPY:
    from scipy.spatial.transform import Rotation as SciRotation


def matrices(q):
    """Rotation matrices of xyzw rows (numpy)."""
    x, y, z, w = np.moveaxis(np.asarray(q), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


class MeanTest(unittest.TestCase):
    @needs_scipy
    def test_matches_scipy_with_and_without_weights(self):
        rng = np.random.default_rng(1)
        q = random_quats(40, rng)
        w = rng.uniform(0, 3, size=40)
        for weights in (None, w):
            got = Rotation.from_quat(q).mean(weights).as_quat()
            want = SciRotation.from_quat(q).mean(weights).as_quat()
            self.assertEqual(got.shape, (4,))
            self.assertLess(angle_between(got, want)[0], 1e-10)

    def test_minimizes_the_chordal_cost(self):
        # sum w ||A_i - M||_F^2 at the mean is below its value at nearby rotations (independent of scipy).
        rng = np.random.default_rng(2)
        q = random_quats(30, rng)
        w = rng.uniform(0.1, 2, size=30)
        m = Rotation.from_quat(q).mean(w).as_quat()

        def cost(mq):
            return np.sum(w[:, None, None] * (matrices(q) - matrices(mq)) ** 2)

        base = cost(m)
        for _ in range(20):
            d = rng.normal(size=3) * 1e-3
            step = np.concatenate([d / 2, [1.0]])
            self.assertGreaterEqual(cost(quat_multiply(m, step / np.linalg.norm(step))), base - 1e-12)

    def test_sign_of_inputs_does_not_matter(self):
        rng = np.random.default_rng(3)
        q = random_quats(10, rng) * 0.05 + np.array([0, 0, 0, 1.0])
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        flipped = q * np.where(rng.random(10) < 0.5, -1, 1)[:, None]
        a = Rotation.from_quat(q).mean().as_quat()
        b = Rotation.from_quat(flipped).mean().as_quat()
        self.assertLess(angle_between(a, b)[0], 1e-12)
        # q and -q alone average to q itself.
        pair = Rotation.from_quat(np.vstack([q[0], -q[0]])).mean().as_quat()
        self.assertLess(angle_between(pair, q[0])[0], 1e-12)

    @needs_scipy
    def test_axis_on_nd_against_scipy_per_group(self):
        rng = np.random.default_rng(4)
        q = random_quats(60, rng).reshape(3, 4, 5, 4)
        w = rng.uniform(0.1, 1, size=(3, 4, 5))
        r = Rotation.from_quat(q)
        for axis in (None, 0, 1, -1, (0, 2), (2, 0, -3), ()):
            got = r.mean(w, axis=axis)
            axes = tuple(range(3)) if axis is None else ((axis,) if isinstance(axis, int) else axis)
            axes = tuple(sorted({a % 3 for a in axes}))
            keep = tuple(i for i in range(3) if i not in axes)
            out_shape = tuple(q.shape[i] for i in keep)
            self.assertEqual(got.as_quat().shape, out_shape + (4,))
            self.assertEqual(got.single, out_shape == ())
            moved = np.transpose(q, keep + axes + (3,)).reshape(int(np.prod(out_shape)), -1, 4)
            moved_w = np.transpose(w, keep + axes).reshape(moved.shape[:2])
            got_flat = got.as_quat().reshape(-1, 4)
            for g in range(moved.shape[0]):
                want = SciRotation.from_quat(moved[g]).mean(moved_w[g]).as_quat()
                self.assertLess(angle_between(got_flat[g], want)[0], 1e-10, (axis, g))

    def test_weights_broadcast_to_the_rotation_shape(self):
        rng = np.random.default_rng(5)
        q = random_quats(12, rng).reshape(3, 4, 4)
        w = np.array([1.0, 0.0, 2.0, 0.5])
        a = Rotation.from_quat(q).mean(w, axis=1).as_quat()
        b = Rotation.from_quat(q).mean(np.broadcast_to(w, (3, 4)).copy(), axis=1).as_quat()
        self.assertLess(angle_between(a, b).max(), 1e-14)
        with self.assertRaisesRegex(ValueError, "broadcastable to rotation shape"):
            Rotation.from_quat(q).mean(np.ones(5), axis=1)

    def test_single_rotation_and_errors(self):
        q = np.array([0.1, 0.2, 0.3, 0.9])
        q /= np.linalg.norm(q)
        one = Rotation.from_quat(q).mean()
        self.assertTrue(one.single)
        self.assertLess(angle_between(one.as_quat(), q)[0], 1e-12)
        with self.assertRaisesRegex(ValueError, "Mean of an empty rotation set is undefined."):
            Rotation.from_quat(np.zeros((0, 4))).mean()
        with self.assertRaisesRegex(ValueError, "Mean of an empty rotation set is undefined."):
            Rotation.from_quat(np.zeros((3, 0, 4))).mean(axis=1)
        r = Rotation.from_quat(random_quats(5, np.random.default_rng(6)))
        with self.assertRaisesRegex(ValueError, "non-negative"):
            r.mean([1, 1, -1, 1, 1])
        with self.assertRaisesRegex(ValueError, "all zero"):
            r.mean(np.zeros(5))
        with self.assertRaisesRegex(ValueError, "finite"):
            r.mean([1, np.inf, 1, 1, 1])
        # the kernels themselves refuse wrong shapes rather than read out of bounds
        with self.assertRaisesRegex(ValueError, "wrong shape"):
            rotkit._rotkit._rotops_reduce(np.zeros((2, 4)), np.zeros((0, 4)), np.zeros((1, 4)))
        with self.assertRaisesRegex(ValueError, "wrong shape"):
            rotkit._rotkit._rotops_spline_eval(np.zeros(3), np.zeros((3, 4)), np.zeros((1, 3, 3)), np.zeros(2), 1)
        with self.assertRaisesRegex(ValueError, "out of bounds"):
            r.mean(axis=1)
        with self.assertRaisesRegex(ValueError, "out of bounds"):
            r.mean(axis=-2)
        with self.assertRaisesRegex(ValueError, "must be None, int, or tuple of ints"):
            r.mean(axis=[0])
        with self.assertRaises(TypeError):
            r.mean(max_iterations=3)  # options need method=

    def test_every_rotkit_method_with_statistics(self):
        rng = np.random.default_rng(7)
        center = random_quats(1, rng)[0]
        noise = np.concatenate([rng.normal(size=(25, 3)) * 0.02, np.ones((25, 1))], axis=1)
        noise /= np.linalg.norm(noise, axis=1, keepdims=True)
        q = quat_multiply(np.broadcast_to(center, (25, 4)), noise)
        r = Rotation.from_quat(q)
        reference = r.mean().as_quat()
        for entry in rotkit.mean_methods():
            name = entry["name"]
            got, stats = r.mean(method=name, return_statistics=True)
            self.assertTrue(got.single)
            self.assertLess(angle_between(got.as_quat(), reference)[0], 0.02, name)
            self.assertEqual(stats.count, 25, name)
            self.assertEqual(len(stats.residuals_rad), 25, name)
            # the statistics describe the rotation returned
            self.assertLess(angle_between(stats.quaternion, got.as_quat())[0], 1e-12, name)  # order='xyzw'
        # the scipy mean's own statistics are the quat-eigen mean's
        plain, stats = r.mean(return_statistics=True)
        self.assertLess(angle_between(plain.as_quat(), reference)[0], 1e-10)
        self.assertTrue(stats.unique)
        # two rotations pi apart: no unique mean; scipy's returns one, the statistics say so
        pi_apart = Rotation.from_quat([[0, 0, 0, 1.0], [1.0, 0, 0, 0]])
        self.assertEqual(pi_apart.mean().as_quat().shape, (4,))
        _, stats = pi_apart.mean(return_statistics=True)
        self.assertFalse(stats.unique)
        self.assertTrue(stats.reason)
        with self.assertRaises(rotkit.DegenerateInput):
            pi_apart.mean(method="quat-eigen")

    def test_robust_method_resists_outliers_and_axis(self):
        rng = np.random.default_rng(8)
        center = random_quats(1, rng)[0]
        noise = np.concatenate([rng.normal(size=(40, 3)) * 0.01, np.ones((40, 1))], axis=1)
        noise /= np.linalg.norm(noise, axis=1, keepdims=True)
        q = quat_multiply(np.broadcast_to(center, (40, 4)), noise)
        q[:10] = random_quats(10, rng)  # 25 % gross outliers
        r = Rotation.from_quat(q)
        robust = r.mean(method="huber", scale_rad=0.05).as_quat()
        self.assertLess(angle_between(robust, center)[0], 0.02)
        self.assertGreater(angle_between(r.mean().as_quat(), center)[0], 2 * angle_between(robust, center)[0])
        # method= with axis: one MeanResult per output rotation
        grid = Rotation.from_quat(q[10:].reshape(3, 10, 4))
        got, stats = grid.mean(axis=1, method="karcher", return_statistics=True)
        self.assertEqual(got.as_quat().shape, (3, 4))
        self.assertEqual(stats.shape, (3,))
        for g in range(3):
            self.assertLess(angle_between(got.as_quat()[g], stats[g].quaternion)[0], 1e-12)
        # the outliers make the geodesic mean non-unique: rotkit says so unless asked
        with self.assertRaises(rotkit.DegenerateInput):
            Rotation.from_quat(q[:10]).mean(method="karcher")
        self.assertEqual(stats[2].count, 10)


class ReduceTest(unittest.TestCase):
    def brute_force(self, p, left, right):
        best = np.full(len(p), -1.0)
        out = np.zeros((len(p), 4))
        li = np.zeros(len(p), dtype=int)
        ri = np.zeros(len(p), dtype=int)
        for j, l in enumerate(left):
            for k, r in enumerate(right):
                q = quat_multiply(quat_multiply(np.broadcast_to(l, p.shape), p), np.broadcast_to(r, p.shape))
                s = np.abs(q[:, 3])
                better = s > best
                best[better], out[better], li[better], ri[better] = s[better], q[better], j, k
        return out, li, ri

    def test_against_brute_force_and_scipy(self):
        # Groups sharing symmetries give exact ties (different (l, r), the same
        # magnitude): the smallest magnitude is compared, and the indices must
        # reproduce the reduced rotation, sign included (scipy keeps the product's sign).
        rng = np.random.default_rng(9)
        p = random_quats(50, rng)
        left = Rotation.create_group("O")
        right = Rotation.create_group("D3")
        reduced, li, ri = Rotation.from_quat(p).reduce(left, right, return_indices=True)
        want, _, _ = self.brute_force(p, left.as_quat(), right.as_quat())
        np.testing.assert_allclose(np.abs(reduced.as_quat()[:, 3]), np.abs(want[:, 3]), atol=1e-15)
        rebuilt = quat_multiply(quat_multiply(left.as_quat()[li], p), right.as_quat()[ri])
        np.testing.assert_allclose(reduced.as_quat(), rebuilt, atol=1e-15)
        if HAVE_SCIPY:
            s_left = SciRotation.from_quat(left.as_quat())
            s_right = SciRotation.from_quat(right.as_quat())
            s_red = SciRotation.from_quat(p).reduce(s_left, s_right)
            np.testing.assert_allclose(np.abs(reduced.as_quat()[:, 3]), np.abs(s_red.as_quat()[:, 3]), atol=1e-15)
            # without shared symmetries there are no ties: the same indices as scipy
            s_c5 = SciRotation.from_quat(Rotation.create_group("C5", "x").as_quat())
            red, li, ri = Rotation.from_quat(p).reduce(Rotation.create_group("C5", "x"), return_indices=True)
            s_red, s_li, _ = SciRotation.from_quat(p).reduce(s_c5, return_indices=True)
            np.testing.assert_array_equal(li, s_li)
            np.testing.assert_allclose(red.as_quat(), s_red.as_quat(), atol=1e-15)

    def test_one_side_single_and_no_groups(self):
        rng = np.random.default_rng(10)
        p = random_quats(8, rng)
        g = Rotation.create_group("T")
        red, li, ri = Rotation.from_quat(p).reduce(left=g, return_indices=True)
        self.assertIsNone(ri)
        self.assertEqual(li.shape, (8,))
        magnitude = angle_between(red.as_quat(), np.array([0, 0, 0, 1.0]))
        for j, l in enumerate(g.as_quat()):
            alt = quat_multiply(np.broadcast_to(l, p.shape), p)
            self.assertTrue(np.all(magnitude <= angle_between(alt, np.array([0, 0, 0, 1.0])) + 1e-12))
        red, li, ri = Rotation.from_quat(p).reduce(right=g, return_indices=True)
        self.assertIsNone(li)
        single = Rotation.from_quat(p[0]).reduce(g, g)
        self.assertTrue(single.single)
        same, a, b = Rotation.from_quat(p).reduce(return_indices=True)
        self.assertIsNone(a)
        self.assertIsNone(b)
        np.testing.assert_array_equal(same.as_quat(), Rotation.from_quat(p).as_quat())
        with self.assertRaises(TypeError):
            Rotation.from_quat(p).reduce(left=p)

    def test_reduced_pi_rotation_by_its_own_group(self):
        # pi about z reduced by C2 about z is the identity.
        red = Rotation.from_quat([0, 0, 1.0, 0]).reduce(Rotation.create_group("C2"))
        self.assertLess(angle_between(red.as_quat(), [0, 0, 0, 1.0])[0], 1e-7)


class CreateGroupTest(unittest.TestCase):
    def assert_closed_group(self, q, size):
        self.assertEqual(q.shape, (size, 4))
        # distinct rotations, and closed under composition
        gram = np.abs(q @ q.T)
        np.testing.assert_allclose(np.diag(gram), 1, atol=1e-14)
        self.assertLess((gram - np.eye(size)).max(), 1 - 1e-6)
        for p in q:
            products = quat_multiply(np.broadcast_to(p, q.shape), q)
            self.assertLess(np.min(1 - np.abs(products @ q.T), axis=1).max(), 1e-12)

    def test_sizes_closure_and_scipy(self):
        for group, size in (("I", 60), ("O", 24), ("T", 12), ("D1", 2), ("D5", 10), ("C1", 1), ("C7", 7),
                            ("D2", 4)):
            for axis in ("X", "y", "Z"):
                q = Rotation.create_group(group, axis).as_quat()
                self.assert_closed_group(q, size)
                if HAVE_SCIPY:
                    s = SciRotation.create_group(group, axis).as_quat()
                    # the same set of rotations
                    self.assertLess(np.min(1 - np.abs(q @ s.T), axis=1).max(), 1e-12, group)
                    # the same elements in the same order (reduce's indices are scipy's)
                    np.testing.assert_allclose(q, s, atol=1e-15, err_msg=group)

    def test_errors(self):
        with self.assertRaisesRegex(ValueError, "must be a string"):
            Rotation.create_group(3)
        with self.assertRaisesRegex(ValueError, "must be one of 'I', 'O', 'T', 'Dn', 'Cn'"):
            Rotation.create_group("Q")
        with self.assertRaisesRegex(ValueError, "positive"):
            Rotation.create_group("C0")
        with self.assertRaisesRegex(ValueError, "`axis` must be one of"):
            Rotation.create_group("C3", axis="W")


class AlignVectorsTest(unittest.TestCase):
    @needs_scipy
    def test_matches_scipy_kabsch_with_sensitivity(self):
        rng = np.random.default_rng(11)
        b = rng.normal(size=(30, 3))
        truth = random_quats(1, rng)[0]
        a = b @ matrices(truth).T + rng.normal(size=(30, 3)) * 0.01
        w = rng.uniform(0.5, 2, size=30)
        for weights in (None, w):
            r, rssd, sens = Rotation.align_vectors(a, b, weights, return_sensitivity=True)
            sr, srssd, ssens = SciRotation.align_vectors(a, b, weights, return_sensitivity=True)
            self.assertTrue(r.single)
            np.testing.assert_allclose(r.as_quat(), sr.as_quat(), atol=1e-12)  # same sign rule (from_matrix)
            self.assertAlmostEqual(rssd, srssd, delta=1e-10)
            np.testing.assert_allclose(sens, ssens, rtol=1e-10)
            # rssd as scipy defines it: sqrt(sum w |a - C b|^2)
            ww = np.ones(30) if weights is None else weights
            direct = np.sqrt(np.sum(ww * np.sum((a - b @ matrices(r.as_quat()).T) ** 2, axis=1)))
            self.assertAlmostEqual(rssd, direct, delta=1e-9)
        two = Rotation.align_vectors(a, b)
        self.assertEqual(len(two), 2)

    def test_rssd_of_an_exact_fit_is_rounding_not_sqrt_eps(self):
        # Vectors that fit exactly: rssd is the residuals' own size (~1e-16),
        # not the ~1e-8 that sum |a|^2 + |b|^2 - 2 sum s leaves by cancellation.
        rng = np.random.default_rng(12)
        for n in (3, 10, 1000):
            b = rng.normal(size=(n, 3))
            a = b @ matrices(random_quats(1, rng)[0]).T
            r, rssd = Rotation.align_vectors(a, b)
            direct = np.sqrt(np.sum((a - b @ matrices(r.as_quat()).T) ** 2))
            self.assertLess(rssd, 1e-13 * np.sqrt(n))
            self.assertAlmostEqual(rssd, direct, delta=1e-14 * np.sqrt(n))

    def test_pi_rotation_and_lengths_as_weights(self):
        # a rotation by pi about z: exact, rssd 0 for unit vectors
        b = np.eye(3)
        a = b @ np.diag([-1.0, -1.0, 1.0]).T
        r, rssd = Rotation.align_vectors(a, b)
        self.assertLess(angle_between(r.as_quat(), [0, 0, 1.0, 0])[0], 1e-12)
        self.assertLess(rssd, 1e-7)

    def test_single_pair_is_the_shortest_rotation(self):
        rng = np.random.default_rng(12)
        for _ in range(5):
            a, b = rng.normal(size=3), rng.normal(size=3) * 3
            r, rssd = Rotation.align_vectors(a, b)
            m = matrices(r.as_quat())
            np.testing.assert_allclose(m @ (b / np.linalg.norm(b)), a / np.linalg.norm(a), atol=1e-12)
            angle = np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))
            self.assertAlmostEqual(angle_between(r.as_quat(), [0, 0, 0, 1.0])[0], angle, delta=1e-12)
            # rssd of a lone finite-weight pair keeps its weight: | |a| - |b| |
            self.assertAlmostEqual(rssd, abs(np.linalg.norm(a) - np.linalg.norm(b)), delta=1e-12)

    def test_single_pair_parallel_and_antiparallel(self):
        r, rssd = Rotation.align_vectors([1.0, 0, 0], [2.0, 0, 0])
        self.assertLess(angle_between(r.as_quat(), [0, 0, 0, 1.0])[0], 1e-15)
        self.assertAlmostEqual(rssd, 1.0)
        for a in ([1.0, 0, 0], [0, 0, -3.0], [1.0, 2.0, 3.0]):
            a = np.array(a)
            r, rssd = Rotation.align_vectors(a, -a)
            np.testing.assert_allclose(matrices(r.as_quat()) @ -a, a, atol=1e-12)
            self.assertAlmostEqual(angle_between(r.as_quat(), [0, 0, 0, 1.0])[0], np.pi, delta=1e-12)
            self.assertLess(rssd, 1e-12)
        # nearly antiparallel: still the shortest rotation, full precision
        a = np.array([1.0, 1e-9, 0])
        r, _ = Rotation.align_vectors(a, [-1.0, 0, 0])
        np.testing.assert_allclose(matrices(r.as_quat()) @ [-1.0, 0, 0], a / np.linalg.norm(a), atol=1e-15)

    def test_infinite_weight_primary(self):
        rng = np.random.default_rng(13)
        b = rng.normal(size=(6, 3))
        truth = random_quats(1, rng)[0]
        a = b @ matrices(truth).T + rng.normal(size=(6, 3)) * 0.05
        w = rng.uniform(0.5, 2, size=6)
        w[2] = np.inf
        r, rssd = Rotation.align_vectors(a, b, w)
        m = matrices(r.as_quat())
        # the primary pair is aligned exactly
        np.testing.assert_allclose(m @ b[2] / np.linalg.norm(b[2]), a[2] / np.linalg.norm(a[2]), atol=1e-12)
        # the secondary cost is minimal over rotations about a_pri (dense scan)
        a_pri = a[2] / np.linalg.norm(a[2])
        secondary = np.arange(6) != 2

        def cost(mat):
            return np.sum(w[secondary] * np.sum((a[secondary] - b[secondary] @ mat.T) ** 2, axis=1))

        best = cost(m)
        for phi in np.linspace(-np.pi, np.pi, 721):
            rot = Rotation.from_quat(np.concatenate([np.sin(phi / 2) * a_pri, [np.cos(phi / 2)]]))
            self.assertGreaterEqual(cost(matrices(rot.as_quat()) @ m), best - 1e-12)
        # rssd leaves the primary out
        self.assertAlmostEqual(rssd, np.sqrt(best), delta=1e-12)
        # the limit of a large finite weight (scipy's documented equivalence)
        w_big = w.copy()
        w_big[2] = 1e9
        r_big, _ = Rotation.align_vectors(a, b, w_big)
        self.assertLess(angle_between(r.as_quat(), r_big.as_quat())[0], 1e-6)

    def test_align_constrain_closed_form(self):
        # primary x -> y exactly; the secondary's residual y -> z: R = [y z x] columns
        b = np.array([[1.0, 0, 0], [1, 1, 0]])
        a = np.array([[0.0, 1, 0], [0, 1, 1]])
        expected = np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]])
        r, rssd = Rotation.align_vectors(a, b, weights=[np.inf, 1])
        np.testing.assert_allclose(matrices(r.as_quat()), expected, atol=1e-15)
        self.assertLess(rssd, 1e-15)
        # a longer secondary: the same rotation, rssd = its length mismatch (1)
        r, rssd = Rotation.align_vectors(a, [[1.0, 0, 0], [1, 2, 0]], weights=[np.inf, 1])
        np.testing.assert_allclose(matrices(r.as_quat()), expected, atol=1e-15)
        self.assertAlmostEqual(rssd, 1.0, delta=1e-15)

    def test_near_pi_primary_matches_a_huge_weight(self):
        # primaries nearly antiparallel (1e-4 rad off): the infinite weight and a weight
        # of 1e10 agree to 1e-12 (the SVD's rotation is polished by a Newton step)
        rng = np.random.default_rng(16)
        b = np.array([[-1.0, 0, 0], [0, 1, 0]])
        for _ in range(20):
            axis = rng.normal(size=3)
            axis *= 1e-4 * rng.uniform(0.1, 1) / np.linalg.norm(axis)
            small = np.concatenate([np.sin(np.linalg.norm(axis) / 2) * axis / np.linalg.norm(axis),
                                    [np.cos(np.linalg.norm(axis) / 2)]])
            a = np.array([matrices(small) @ [1.0, 0, 0], [0, 1, 0]])
            r_inf, _ = Rotation.align_vectors(a, b, weights=[np.inf, 1])
            r_big, _ = Rotation.align_vectors(a, b, weights=[1e10, 1])
            np.testing.assert_allclose(matrices(r_inf.as_quat()), matrices(r_big.as_quat()), atol=1e-12)
            np.testing.assert_allclose(matrices(r_inf.as_quat()) @ b[0], a[0], atol=1e-15)

    def test_errors_and_warning(self):
        a = np.eye(3)
        with self.assertRaisesRegex(ValueError, "Only one infinite weight is allowed"):
            Rotation.align_vectors(a, a, [np.inf, np.inf, 1])
        with self.assertRaisesRegex(ValueError, "Cannot return sensitivity matrix"):
            Rotation.align_vectors(a, a, [np.inf, 1, 1], return_sensitivity=True)
        with self.assertRaisesRegex(ValueError, "Cannot return sensitivity matrix"):
            Rotation.align_vectors([1, 0, 0], [0, 1, 0], return_sensitivity=True)
        with self.assertRaisesRegex(ValueError, "Cannot align zero length primary vectors"):
            Rotation.align_vectors([0, 0, 0], [0, 1, 0])
        with self.assertRaisesRegex(ValueError, "may not contain negative values"):
            Rotation.align_vectors(a, a, [1, -1, 1])
        with self.assertRaisesRegex(ValueError, "to have same shapes"):
            Rotation.align_vectors(a, a[:2])
        with self.assertRaisesRegex(ValueError, r"shape \(3,\) or \(N, 3\)"):
            Rotation.align_vectors(np.ones((3, 2)), np.ones((3, 2)))
        with self.assertRaisesRegex(ValueError, "1 dimensional"):
            Rotation.align_vectors(a, a, np.ones((3, 1)))
        with self.assertRaisesRegex(ValueError, "number of values equal to number of input vectors"):
            Rotation.align_vectors(a, a, [1, 1])
        with self.assertRaisesRegex(ValueError, "non-finite"):
            Rotation.align_vectors([[np.nan, 0, 0], [0, 1, 0]], a[:2])
        # parallel vectors: the rotation about them is free
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            Rotation.align_vectors([[1, 0, 0], [2, 0, 0]], [[0, 1, 0], [0, 3, 0]])
        self.assertTrue(any("not uniquely or poorly defined" in str(c.message) for c in caught))


class RobustFitAndFilesTest(unittest.TestCase):
    def test_robust_fit_ignores_outliers(self):
        rng = np.random.default_rng(14)
        b = rng.normal(size=(40, 3))
        b /= np.linalg.norm(b, axis=1, keepdims=True)
        truth = random_quats(1, rng)[0]
        a = b @ matrices(truth).T
        a[:8] = rng.normal(size=(8, 3))  # 20 % outliers
        a /= np.linalg.norm(a, axis=1, keepdims=True)
        plain, _ = Rotation.align_vectors(a, b)
        plain_error = angle_between(plain.as_quat(), truth)[0]
        self.assertGreater(plain_error, 1e-2)
        for kwargs in ({"loss": "cauchy:0.05"}, {"loss": "tukey:0.1"}, {"loss": "tukey:0.05", "ransac_threshold": 0.05}):
            robust, fit = Rotation.align_vectors_robust(a, b, **kwargs)
            self.assertTrue(robust.single)
            # a redescending loss or RANSAC removes the outliers' pull; cauchy keeps a little of it
            self.assertLess(angle_between(robust.as_quat(), truth)[0], min(1e-3, plain_error / 20), kwargs)
            self.assertLess(angle_between(robust.as_quat(), np.roll(fit.quaternion, -1))[0], 1e-12)

    def test_from_file_csv_and_errors(self):
        rng = np.random.default_rng(15)
        q = random_quats(5, rng)  # xyzw
        wxyz = np.roll(q, 1, axis=1)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "q.csv")
            with open(path, "w") as f:
                f.write("w,x,y,z\n")
                for row in wxyz:
                    f.write(",".join(f"{v:.17g}" for v in row) + "\n")
            r = Rotation.from_file(path)
            self.assertEqual(r.as_quat().shape, (5, 4))
            self.assertLess(angle_between(r.as_quat(), q).max(), 1e-14)
            r2, data = Rotation.from_file(path, format="csv", return_data=True)
            self.assertEqual(len(data["lines"]), 5)
            with open(path, "a") as f:
                f.write("1,2,x,4\n")
            with self.assertRaisesRegex(rotkit.ParseError, "q.csv:7"):
                Rotation.from_file(path)
            # a format that fixes its order (TUM: qx qy qz qw), with its times
            tum = os.path.join(d, "poses.txt")
            with open(tum, "w") as f:
                f.write("# timestamp tx ty tz qx qy qz qw\n")
                for i, row in enumerate(q):
                    f.write(f"{i * 0.5} 0 0 0 " + " ".join(f"{v:.17g}" for v in row) + "\n")
            r, data = Rotation.from_file(tum, format="tum", return_data=True)
            self.assertLess(angle_between(r.as_quat(), q).max(), 1e-14)
            np.testing.assert_array_equal(data["times"], np.arange(5) * 0.5)
            r = Rotation.from_file(tum, format="tum", order="xyzw")
            self.assertLess(angle_between(r.as_quat(), q).max(), 1e-14)


if __name__ == "__main__":
    unittest.main()
