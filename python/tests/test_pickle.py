"""The streaming accumulators beyond one process: pickle keeps their
sufficient statistics exactly (a restored accumulator behaves bit for bit as
the original), partial accumulators merged after a pickle round trip give the
answer of one accumulator over all the data and of the batch mean, and a
corrupted state is refused with a clear error."""

import copy
import math
import pickle
import unittest

import numpy as np

from support import Rotation, needs_scipy, rotkit, same_rotation_quat, wxyz_from_xyzw

ACCUMULATORS = (rotkit.ChordalAccumulator, rotkit.QuaternionEigenAccumulator)


def readings(n, sigma, seed):
    center = rotkit.random_rotations(1, seed=seed)[0]
    q = rotkit.perturb_gaussian(np.tile(center, (n, 1)), sigma, seed=seed + 1)
    signs = np.where(np.random.default_rng(seed).random(n) < 0.5, -1.0, 1.0)
    return q * signs[:, None]


def filled(cls, q, w=None):
    a = cls()
    a.add(q, w)
    return a


def same_result(test, a, b):
    """Bit-for-bit the same mean and statistics."""
    ra, rb = a.result(allow_degenerate=True), b.result(allow_degenerate=True)
    test.assertTrue(np.array_equal(ra.quaternion, rb.quaternion))
    test.assertTrue(np.array_equal(ra.scatter_covariance, rb.scatter_covariance))
    test.assertEqual(ra.eigengap, rb.eigengap)
    test.assertEqual((ra.count, ra.total_weight, ra.effective_count), (rb.count, rb.total_weight, rb.effective_count))


class PickleRoundTrip(unittest.TestCase):
    def test_every_protocol_restores_the_state_exactly(self):
        q = readings(50, 0.3, seed=1)
        w = np.random.default_rng(2).uniform(0.1, 5.0, size=len(q))
        for cls in ACCUMULATORS:
            a = filled(cls, q, w)
            for protocol in range(pickle.HIGHEST_PROTOCOL + 1):
                with self.subTest(cls=cls.__name__, protocol=protocol):
                    b = pickle.loads(pickle.dumps(a, protocol=protocol))
                    self.assertIsInstance(b, cls)
                    self.assertEqual(b.state, a.state)
                    self.assertEqual((b.count, b.total_weight), (a.count, a.total_weight))
                    same_result(self, a, b)

    def test_a_restored_accumulator_goes_on_as_the_original(self):
        # Adding and merging after the round trip: the same bits as without it,
        # including a new largest weight (the power-of-two unit rescales).
        first, more = readings(40, 0.5, seed=3), readings(30, 0.5, seed=4)
        w_more = np.geomspace(1e-3, 1e6, len(more))
        for cls in ACCUMULATORS:
            with self.subTest(cls=cls.__name__):
                original = filled(cls, first)
                restored = pickle.loads(pickle.dumps(original))
                other = filled(cls, more, w_more)
                for acc in (original, restored):
                    acc.add(more[:5], w_more[:5])
                    acc.merge(pickle.loads(pickle.dumps(other)))
                self.assertEqual(restored.state, original.state)
                same_result(self, original, restored)

    def test_copy_and_deepcopy(self):
        q = readings(20, 0.2, seed=5)
        for cls in ACCUMULATORS:
            a = filled(cls, q)
            for b in (copy.copy(a), copy.deepcopy(a)):
                self.assertEqual(b.state, a.state)
                b.add(q[:3])  # the copy is independent
                self.assertEqual(a.count, len(q))

    def test_empty_accumulator_round_trips_and_still_has_no_mean(self):
        for cls in ACCUMULATORS:
            b = pickle.loads(pickle.dumps(cls()))
            self.assertEqual((b.count, b.total_weight), (0, 0.0))
            with self.assertRaises(rotkit.InvalidInput):
                b.result()

    def test_zero_weights_are_counted_but_carry_no_unit(self):
        q = readings(4, 0.1, seed=6)
        for cls in ACCUMULATORS:
            b = pickle.loads(pickle.dumps(filled(cls, q, np.zeros(4))))
            self.assertEqual((b.count, b.total_weight), (4, 0.0))
            with self.assertRaises(rotkit.InvalidInput):
                b.result()

    def test_extreme_weight_scales_survive(self):
        # 1e-300 and 1e300: the sums are kept in a power-of-two unit, which the
        # state carries; a float-rounded state would under- or overflow.
        q = readings(10, 0.3, seed=7)
        for cls in ACCUMULATORS:
            tiny, huge = filled(cls, q, np.full(10, 1e-300)), filled(cls, q, np.full(10, 1e300))
            for a in (tiny, huge):
                b = pickle.loads(pickle.dumps(a))
                same_result(self, a, b)
                self.assertAlmostEqual(b.result().effective_count, 10.0, delta=1e-12)


class MergedPartials(unittest.TestCase):
    @needs_scipy
    def test_pickled_partials_merged_equal_one_accumulator_and_the_batch_mean(self):
        q = readings(400, 0.4, seed=8)
        w = np.random.default_rng(9).uniform(0.1, 4.0, size=len(q))
        expected = wxyz_from_xyzw(Rotation.from_quat(q[:, [1, 2, 3, 0]]).mean(weights=w).as_quat())
        bounds = [0, 7, 150, 151, 300, 400]  # uneven partitions, one of a single row
        for cls in ACCUMULATORS:
            with self.subTest(cls=cls.__name__):
                whole = filled(cls, q, w)
                partials = [pickle.dumps(filled(cls, q[a:b], w[a:b])) for a, b in zip(bounds, bounds[1:])]
                merged = cls()
                for blob in partials:
                    merged.merge(pickle.loads(blob))
                m, one = merged.result(), whole.result()
                self.assertEqual(merged.count, len(q))
                self.assertAlmostEqual(merged.total_weight, w.sum(), delta=1e-12 * w.sum())
                self.assertLess(same_rotation_quat(m.quaternion, one.quaternion), 1e-13)
                self.assertLess(same_rotation_quat(m.quaternion, expected), 1e-12)
                self.assertLess(np.abs(m.scatter_covariance - one.scatter_covariance).max(), 1e-14)
                self.assertAlmostEqual(m.effective_count, one.effective_count, delta=1e-9)
                batch = rotkit.quaternion_eigen_mean(q, w)
                self.assertAlmostEqual(m.eigengap, batch.eigengap, delta=1e-12)


class CorruptedState(unittest.TestCase):
    def refused(self, cls, state, words):
        with self.assertRaises(rotkit.InvalidInput) as caught:
            cls(state)
        for word in words:
            self.assertIn(word, str(caught.exception))

    def test_bad_fields_are_refused_naming_them(self):
        a = filled(rotkit.QuaternionEigenAccumulator, readings(10, 0.2, seed=10))
        good = a.state

        def changed(**fields):
            s = copy.deepcopy(good)
            s.update(fields)
            return s

        cls = rotkit.QuaternionEigenAccumulator
        self.refused(cls, changed(weight_unit=3.0), ["power of two"])
        self.refused(cls, changed(weight_sum=math.nan), ["weight sums"])
        self.refused(cls, changed(weight_sum=-1.0), ["weight sums"])
        self.refused(cls, changed(k=[math.inf] + good["k"][1:]), ["K[0]"])
        self.refused(cls, changed(k=[-1.0] + good["k"][1:]), ["negative"])
        self.refused(cls, changed(k=good["k"][:9]), ["'k'", "10"])
        self.refused(cls, changed(count=0), ["without a sample"])
        self.refused(cls, changed(count=-1), ["count"])
        self.refused(cls, changed(format=2), ["format 2"])
        self.refused(cls, changed(unit_norm_tolerance=-1.0), ["unit_norm_tolerance"])
        missing = copy.deepcopy(good)
        del missing["weight_sq_sum"]
        self.refused(cls, missing, ["missing 'weight_sq_sum'"])
        self.refused(cls, [1, 2, 3], ["must be a dict"])
        self.refused(cls, None, ["must be a dict"])
        # Sums without a unit: an empty accumulator claiming a weight.
        empty = cls().state
        empty["weight_sum"] = 1.0
        self.refused(cls, empty, ["without a weight unit"])

    def test_chordal_matrix_part_is_checked(self):
        cls = rotkit.ChordalAccumulator
        good = filled(cls, readings(5, 0.2, seed=11)).state
        bad = copy.deepcopy(good)
        bad["matrix_sum"] = [1.0] * 9  # a matrix sum without a matrix unit
        self.refused(cls, bad, ["matrix sum without a weight unit"])
        bad = copy.deepcopy(good)
        bad["matrix_unit"] = 0.75
        bad["matrix_count"] = 1
        self.refused(cls, bad, ["matrix weight unit", "power of two"])
        self.assertEqual(cls(good).state, good)

    def test_unpickling_a_foreign_state_raises(self):
        a = filled(rotkit.ChordalAccumulator, readings(5, 0.2, seed=12))
        blob = pickle.dumps(a).replace(b"matrix_unit", b"matrix_unix")
        with self.assertRaises(rotkit.InvalidInput):
            pickle.loads(blob)


if __name__ == "__main__":
    unittest.main()
