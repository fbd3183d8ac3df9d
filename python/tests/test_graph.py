"""rotkit's multiple rotation averaging in Python (rotkit.average_graph,
read_view_graph, graph_methods) against a small numpy reference: noise-free
graphs built in numpy are recovered exactly by every method of the registry,
the chordal cost recomputed in numpy from the returned rotations equals the
reported one, ids of any int64 value survive, relabeling and edge reversal
change nothing, and bad arrays are refused with rotkit.InvalidInput.

One test per registry method (test_noise_free_recovery_<name>, ...), so that
`-k spanning_tree` runs one method alone where the others are still stubs."""

import math
import os
import subprocess
import tempfile
import unittest

import numpy as np

from support import rotkit


# ---- the numpy reference: Hamilton quaternions (w, x, y, z), matrices ----

def qmul(a, b):
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def qconj(q):
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def qmatrix(q):
    """Rotation matrices of unit quaternions (..., 4) -> (..., 3, 3)."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1)], axis=-2)


def random_quaternions(n, rng):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def angles(r1, r2):
    """Geodesic angles between stacks of rotation matrices, from the chord
    (precise near 0): theta = 2 asin(||A - B||_F / (2 sqrt 2))."""
    chord = np.linalg.norm(np.asarray(r1) - np.asarray(r2), axis=(-2, -1))
    return 2.0 * np.arcsin(np.clip(chord / (2.0 * math.sqrt(2.0)), 0.0, 1.0))


def random_graph(n, extra, rng):
    """A random spanning tree (node k joined to an earlier node) plus `extra` distinct other pairs."""
    pairs = [(int(rng.integers(0, k)), k) for k in range(1, n)]
    seen = {tuple(sorted(p)) for p in pairs}
    while len(pairs) < n - 1 + extra:
        i, j = (int(v) for v in rng.integers(0, n, size=2))
        if i != j and tuple(sorted((i, j))) not in seen:
            seen.add(tuple(sorted((i, j))))
            pairs.append((i, j))
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def edge_rotations(truth, i, j):
    """R_ij = R_i^T R_j as quaternions: conj(q_i) q_j."""
    return qmul(qconj(truth[i]), truth[j])


def noisy(q, sigma, rng):
    """q exp(e), e ~ N(0, sigma^2 I): a right perturbation."""
    e = rng.normal(scale=sigma, size=(len(q), 3))
    theta = np.linalg.norm(e, axis=1, keepdims=True)
    axis = np.where(theta > 0, e / np.where(theta > 0, theta, 1), 0)
    d = np.hstack([np.cos(theta / 2), np.sin(theta / 2) * axis])
    return qmul(q, d)


def chordal_cost(result_ids, result_q, from_ids, to_ids, q_ij, information):
    """sum kappa_ij ||R_j - R_i R_ij||_F^2, kappa = 6 / tr(information^-1), in numpy."""
    index = {int(v): k for k, v in enumerate(result_ids)}
    R = qmatrix(result_q)
    Ri = R[[index[int(v)] for v in from_ids]]
    Rj = R[[index[int(v)] for v in to_ids]]
    kappa = 6.0 / np.trace(np.linalg.inv(information), axis1=1, axis2=2)
    return float(np.sum(kappa * np.sum((Rj - Ri @ qmatrix(q_ij)) ** 2, axis=(1, 2))))


def aligned_to_anchor(truth_q, anchor):
    """The truth in the answer's gauge: the anchor's rotation the identity, R_i <- R_a^T R_i."""
    return qmatrix(qmul(qconj(truth_q[anchor]), truth_q))


METHODS = [m["name"] for m in rotkit.graph_methods()]
METHOD = {m["name"]: m for m in rotkit.graph_methods()}


class Registry(unittest.TestCase):
    def test_graph_methods_lists_names_summaries_and_traits(self):
        self.assertGreaterEqual(len(METHODS), 7)
        self.assertEqual(len(set(METHODS)), len(METHODS))
        for m in rotkit.graph_methods():
            self.assertEqual(set(m), {"name", "summary", "robust", "certifies", "iterative", "uses_ceres"})
            self.assertTrue(m["summary"])
        self.assertTrue(any(m["certifies"] for m in rotkit.graph_methods()))

    @unittest.skipUnless(os.environ.get("ROTKIT_CLI"), "ROTKIT_CLI (the built command line) is not set")
    def test_the_command_line_offers_the_same_methods(self):
        help_text = subprocess.run([os.environ["ROTKIT_CLI"], "average-graph", "--help"], capture_output=True,
                                   text=True, check=True).stdout
        for name in METHODS:
            self.assertIn(name, help_text)

    def test_unknown_method_names_the_registry(self):
        with self.assertRaises(rotkit.InvalidInput) as ctx:
            rotkit.average_graph([0], [1], [[1.0, 0, 0, 0]], method="nope")
        for name in METHODS:
            self.assertIn(name, str(ctx.exception))


def _method_tests(name):
    """The per-method properties, as test methods named after the method."""
    safe = name.replace("-", "_")

    def test_noise_free_recovery(self):
        rng = np.random.default_rng(3)
        n = 40
        truth = random_quaternions(n, rng)
        i, j = random_graph(n, 60, rng)
        q_ij = edge_rotations(truth, i, j)
        # Random signs: q and -q are one rotation.
        q_ij *= np.where(rng.random(len(q_ij)) < 0.5, -1.0, 1.0)[:, None]
        r = rotkit.average_graph(i, j, q_ij, method=name)
        np.testing.assert_array_equal(r.ids, np.arange(n))
        self.assertEqual(r.quaternions.shape, (n, 4))
        self.assertTrue((r.quaternions[:, 0] >= 0).all(), "canonical: w >= 0")
        self.assertLess(angles(qmatrix(r.quaternions), aligned_to_anchor(truth, 0)).max(), 1e-9)
        self.assertLess(r.edge_residuals_rad.max(), 1e-8)
        self.assertFalse(r.edge_outliers.any())
        self.assertEqual(r.outlier_edges, 0)
        self.assertTrue(r.converged)
        self.assertLess(r.chordal_cost, 1e-14)
        self.assertEqual(r.certified, METHOD[name]["certifies"])
        self.assertEqual(r.lambda_min is None, not METHOD[name]["certifies"])
        self.assertEqual(len(r.components), 1)
        self.assertEqual(r.components[0]["anchor"], 0)
        np.testing.assert_array_equal(r.component, np.zeros(n, dtype=np.int64))
        self.assertEqual(r.method, name)

    def test_chordal_cost_matches_numpy(self):
        rng = np.random.default_rng(4)
        n = 30
        truth = random_quaternions(n, rng)
        i, j = random_graph(n, 50, rng)
        q_ij = noisy(edge_rotations(truth, i, j), math.radians(3), rng)
        # Anisotropic, per-edge information: A A^T + c I.
        a = rng.normal(size=(len(i), 3, 3))
        info = (a @ np.transpose(a, (0, 2, 1)) + 0.5 * np.eye(3)) * 100.0
        r = rotkit.average_graph(i, j, q_ij, information=info, method=name)
        cost = chordal_cost(r.ids, r.quaternions, i, j, q_ij, info)
        self.assertAlmostEqual(r.chordal_cost, cost, delta=1e-9 * cost)
        if not METHOD[name]["robust"]:
            # The chordal-cost methods minimize (or report) the chordal cost itself.
            self.assertAlmostEqual(r.cost, cost, delta=1e-9 * cost)
        # Residual angles |log(R_ij^T R_i^T R_j)| in numpy.
        R = qmatrix(r.quaternions)
        self.assertLess(np.abs(r.edge_residuals_rad - angles(R[i] @ qmatrix(q_ij), R[j])).max(), 1e-9)

    def test_scalar_weights_are_isotropic_information(self):
        rng = np.random.default_rng(5)
        n = 15
        truth = random_quaternions(n, rng)
        i, j = random_graph(n, 20, rng)
        q_ij = noisy(edge_rotations(truth, i, j), math.radians(2), rng)
        w = rng.uniform(10, 1000, size=len(i))
        by_weight = rotkit.average_graph(i, j, q_ij, weights=w, method=name)
        by_info = rotkit.average_graph(i, j, q_ij, information=w[:, None, None] * np.eye(3), method=name)
        self.assertLess(angles(qmatrix(by_weight.quaternions), qmatrix(by_info.quaternions)).max(), 1e-12)
        self.assertAlmostEqual(by_weight.chordal_cost, by_info.chordal_cost, delta=1e-12 * by_info.chordal_cost)

    def test_planted_outliers_are_flagged(self):
        """20% of the edges replaced by random rotations, 1 degree noise on the
        others: the global robust methods flag exactly the planted ones."""
        rng = np.random.default_rng(10)
        n = 60
        truth = random_quaternions(n, rng)
        i, j = random_graph(n, 240, rng)
        q_ij = noisy(edge_rotations(truth, i, j), math.radians(1), rng)
        planted = np.zeros(len(i), dtype=bool)
        planted[rng.choice(len(i), size=len(i) // 5, replace=False)] = True
        q_ij[planted] = random_quaternions(int(planted.sum()), rng)
        # The edges' information is the inliers' noise, 1 / (1 deg)^2, as a file from the generator says.
        r = rotkit.average_graph(i, j, q_ij, weights=np.full(len(i), math.radians(1) ** -2), method=name)
        np.testing.assert_array_equal(r.edge_outliers, planted)
        self.assertEqual(r.outlier_edges, int(planted.sum()))
        # The answer is the inliers' (within a few noise sigmas of the truth, anchor gauge).
        self.assertLess(angles(qmatrix(r.quaternions), aligned_to_anchor(truth, 0)).max(), math.radians(3))

    tests = {"test_noise_free_recovery_" + safe: test_noise_free_recovery,
             "test_chordal_cost_matches_numpy_" + safe: test_chordal_cost_matches_numpy,
             "test_scalar_weights_are_isotropic_information_" + safe: test_scalar_weights_are_isotropic_information}
    # The global robust methods (not a local refinement from the chordal start, which 20% outliers wreck).
    if METHOD[name]["robust"] and not METHOD[name]["uses_ceres"]:
        tests["test_planted_outliers_are_flagged_" + safe] = test_planted_outliers_are_flagged
    return tests


EveryMethod = type("EveryMethod", (unittest.TestCase,),
                   {k: v for name in METHODS for k, v in _method_tests(name).items()})


class IdsAndInvariances(unittest.TestCase):
    """With the spanning tree (the initializer every other method starts
    from): what the bindings must keep whatever the method."""

    def setUp(self):
        rng = np.random.default_rng(6)
        self.n = 12
        self.truth = random_quaternions(self.n, rng)
        self.i, self.j = random_graph(self.n, 15, rng)
        self.q = noisy(edge_rotations(self.truth, self.i, self.j), math.radians(2), rng)
        # Distinct weights: one maximum-weight spanning tree.
        self.w = rng.uniform(1, 100, size=len(self.i))

    def solve(self, i, j, q, **kw):
        return rotkit.average_graph(i, j, q, weights=kw.pop("weights", self.w), method="spanning-tree", **kw)

    def test_huge_and_negative_ids_round_trip(self):
        labels = np.array([-2**63, -5, 0, 7, 2**40 + 3, 2**53 + 1, 2**62, 2**63 - 1, -2**62, 11, 12, 13],
                          dtype=np.int64)
        base = self.solve(self.i, self.j, self.q)
        relabeled = self.solve(labels[self.i], labels[self.j], self.q)
        order = np.argsort(labels)
        np.testing.assert_array_equal(relabeled.ids, labels[order])
        self.assertEqual(relabeled.ids.dtype, np.int64)
        # The anchor moved to the lowest id (-2^63 = old view 0): compare gauge-free R_a^T R_b.
        Rb = qmatrix(base.quaternions)
        Rr = dict(zip(relabeled.ids.tolist(), qmatrix(relabeled.quaternions)))
        for a in range(self.n):
            for b in range(self.n):
                self.assertLess(angles(Rb[a].T @ Rb[b], Rr[int(labels[a])].T @ Rr[int(labels[b])]), 1e-12)
        self.assertEqual(relabeled.components[0]["anchor"], -2**63)
        # uint64 and Python ints are read exactly too.
        unsigned = np.arange(self.n, dtype=np.uint64) * np.uint64(2**59) + np.uint64(1)  # up to 11 * 2^59 + 1 < 2^63
        as_uint = self.solve(unsigned[self.i], unsigned[self.j], self.q)
        np.testing.assert_array_equal(as_uint.ids, unsigned.astype(np.int64))
        listed = self.solve([int(v) for v in labels[self.i]], [int(v) for v in labels[self.j]], self.q)
        np.testing.assert_array_equal(listed.ids, relabeled.ids)

    def test_edge_reversal_changes_nothing(self):
        base = self.solve(self.i, self.j, self.q)
        flip = np.arange(len(self.i)) % 2 == 0
        i = np.where(flip, self.j, self.i)
        j = np.where(flip, self.i, self.j)
        q = np.where(flip[:, None], qconj(self.q), self.q)
        reversed_ = self.solve(i, j, q)
        self.assertLess(angles(qmatrix(base.quaternions), qmatrix(reversed_.quaternions)).max(), 1e-12)
        np.testing.assert_allclose(base.edge_residuals_rad, reversed_.edge_residuals_rad, atol=1e-12)

    def test_anchor_and_order(self):
        r = self.solve(self.i, self.j, self.q, anchor=5)
        np.testing.assert_allclose(r.quaternions[5], [1, 0, 0, 0], atol=1e-15)
        self.assertEqual(r.components[0]["anchor"], 5)
        xyzw = self.solve(self.i, self.j, self.q[:, [1, 2, 3, 0]], anchor=5, order="xyzw")
        np.testing.assert_allclose(xyzw.quaternions[:, [3, 0, 1, 2]], r.quaternions, atol=1e-15)
        with self.assertRaises(rotkit.InvalidInput):
            self.solve(self.i, self.j, self.q, anchor=1000)  # in no edge

    def test_components_and_unsolved_views(self):
        # Two copies of the graph, the second relabeled +100; view 500 declared, in no edge.
        i = np.concatenate([self.i, self.i + 100])
        j = np.concatenate([self.j, self.j + 100])
        q = np.vstack([self.q, self.q])
        views = np.concatenate([np.arange(self.n), np.arange(self.n) + 100, [500]])
        r = self.solve(i, j, q, weights=np.concatenate([self.w, self.w]), views=views)
        self.assertEqual(len(r.components), 2)
        self.assertEqual([c["anchor"] for c in r.components], [0, 100])
        np.testing.assert_array_equal(r.component, np.repeat([0, 1], self.n))
        np.testing.assert_array_equal(r.unsolved_views, [500])
        self.assertNotIn(500, r.ids.tolist())
        self.assertTrue(any("disconnected" in w for w in r.warnings))
        # The same answer in each component's own gauge.
        self.assertLess(angles(qmatrix(r.quaternions[:self.n]), qmatrix(r.quaternions[self.n:])).max(), 1e-12)
        # An edge to a view the declaration lacks.
        with self.assertRaises(rotkit.InvalidInput) as ctx:
            self.solve(i, j, q, weights=np.concatenate([self.w, self.w]), views=views[:-2])
        self.assertIn("average_graph: edge", str(ctx.exception))


class BadInput(unittest.TestCase):
    def setUp(self):
        self.i = np.array([0, 1, 2])
        self.j = np.array([1, 2, 0])
        self.q = np.tile([1.0, 0, 0, 0], (3, 1))

    def refused(self, text=None, **kw):
        args = dict(from_ids=self.i, to_ids=self.j, quaternions=self.q, method="spanning-tree")
        args.update(kw)
        with self.assertRaises(rotkit.InvalidInput) as ctx:
            rotkit.average_graph(**args)
        if text:
            self.assertIn(text, str(ctx.exception))
        return str(ctx.exception)

    def test_ids_must_be_integers(self):
        self.refused("from_ids must be integer view ids", from_ids=self.i.astype(float))
        self.refused("to_ids must be integer view ids", to_ids=self.j.astype(bool))
        self.refused("from_ids must be integer view ids", from_ids=np.array(["0", "1", "2"]))
        self.refused("from_ids", from_ids=[0, None, 2])
        self.refused("from_ids must have shape (M,)", from_ids=self.i.reshape(3, 1))
        self.refused("does not fit a signed 64-bit view id", from_ids=np.array([0, 2**63, 2], dtype=np.uint64))
        self.refused("masked", from_ids=np.ma.masked_array(self.i, mask=[0, 1, 0]))

    def test_shapes_and_lengths(self):
        self.refused("from_ids and to_ids", to_ids=self.j[:2])
        self.refused("quaternions", quaternions=self.q[:, :3])
        self.refused("quaternions must have shape (M, 4)", quaternions=self.q[:2])
        self.refused("quaternions must be real numbers", quaternions=self.q.astype(complex))
        self.refused("information must have shape (M, 3, 3)", information=np.eye(3))
        self.refused("not both", information=np.tile(np.eye(3), (3, 1, 1)), weights=np.ones(3))
        self.refused("weights", weights=np.ones(2))

    def test_values(self):
        q = self.q.copy()
        q[1, 2] = np.nan
        self.refused("quaternions", quaternions=q)
        self.refused("quaternions", quaternions=np.zeros((3, 4)))
        self.refused("self-loop", to_ids=np.array([1, 1, 0]))
        info = np.tile(np.eye(3), (3, 1, 1))
        info[2] = -info[2]
        self.assertIn("average_graph: edge 2", self.refused("positive definite", information=info))
        self.refused("no edges", from_ids=[], to_ids=[], quaternions=np.zeros((0, 4)))

    def test_argument_types(self):
        self.refused("method", method=3)
        self.refused("order", order="zyxw")
        self.refused("anchor", anchor=1.0)
        self.refused("covariance", covariance="yes")
        self.refused("loss", loss="nope:1")


class ReadViewGraph(unittest.TestCase):
    def test_a_g2o_file_in_numpy_units(self):
        rng = np.random.default_rng(8)
        q = random_quaternions(3, rng)
        w = [4.0, 9.0, 16.0]
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "g.g2o")
            with open(path, "w") as f:
                for v in (10, 30, 20):  # declared in this order, kept so
                    f.write("VERTEX_SE3:QUAT {} 0 0 0 0 0 0 1\n".format(v))
                for (a, b), qk, wk in zip([(10, 20), (20, 30), (30, 10)], q, w):
                    info = "1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 {g} 0 0 {g} 0 {g}".format(g=4 * wk)  # g2o: q.vec ~ e/2
                    f.write("EDGE_SE3:QUAT {} {} 0 0 0 {!r} {!r} {!r} {!r} {}\n".format(
                        a, b, qk[1], qk[2], qk[3], qk[0], info))
            g = rotkit.read_view_graph(path)
            np.testing.assert_array_equal(g["from_ids"], [10, 20, 30])
            np.testing.assert_array_equal(g["to_ids"], [20, 30, 10])
            self.assertEqual(g["from_ids"].dtype, np.int64)
            np.testing.assert_array_equal(g["views"], [10, 30, 20])
            np.testing.assert_array_equal(g["lines"], [4, 5, 6])
            canonical = q * np.where(q[:, :1] < 0, -1.0, 1.0)
            np.testing.assert_allclose(g["quaternions"], canonical, atol=1e-15)
            np.testing.assert_allclose(g["information"], np.array(w)[:, None, None] * np.eye(3), rtol=1e-15)
            xyzw = rotkit.read_view_graph(path, format="g2o", order="xyzw")
            np.testing.assert_allclose(xyzw["quaternions"], canonical[:, [1, 2, 3, 0]], atol=1e-15)
            # Straight into average_graph.
            r = rotkit.average_graph(g["from_ids"], g["to_ids"], g["quaternions"], information=g["information"],
                                     views=g["views"], method="spanning-tree")
            np.testing.assert_array_equal(r.ids, [10, 20, 30])
            with self.assertRaises(rotkit.InvalidInput):
                rotkit.read_view_graph(path, format="tum")
            with open(path, "a") as f:
                f.write("EDGE_SE3:QUAT 10 20 0 0 0 nan 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n")
            with self.assertRaises(rotkit.ParseError) as ctx:
                rotkit.read_view_graph(path)
            self.assertIn(path + ":7:", str(ctx.exception))

    def test_shared_small_grid(self):
        path = os.path.join(os.environ.get("ROTKIT_SHARED_DATA_DIR", ""), "pose-graphs", "smallGrid3D.g2o")
        if not os.path.exists(path):
            self.skipTest("smallGrid3D.g2o not found under ROTKIT_SHARED_DATA_DIR/pose-graphs")
        g = rotkit.read_view_graph(path)
        self.assertEqual(len(g["views"]), 125)
        self.assertEqual(len(g["from_ids"]), 297)
        np.testing.assert_allclose(np.linalg.norm(g["quaternions"], axis=1), 1.0, atol=1e-15)
        r = rotkit.average_graph(g["from_ids"], g["to_ids"], g["quaternions"], information=g["information"],
                                 views=g["views"], method="spanning-tree")
        self.assertEqual(len(r.ids), 125)
        cost = chordal_cost(r.ids, r.quaternions, g["from_ids"], g["to_ids"], g["quaternions"], g["information"])
        self.assertAlmostEqual(r.chordal_cost, cost, delta=1e-9 * cost)


class Covariance(unittest.TestCase):
    def test_a_chain_accumulates_its_edges(self):
        """Noise-free chain 0-1-2-3, information w I per edge, anchor 0: view k's
        covariance is k / w I (each edge adds an independent right-tangent
        error, moved by an orthogonal adjoint)."""
        rng = np.random.default_rng(9)
        truth = random_quaternions(4, rng)
        i, j = np.arange(3), np.arange(1, 4)
        w = 400.0
        r = rotkit.average_graph(i, j, edge_rotations(truth, i, j), weights=np.full(3, w), method="spanning-tree",
                                 covariance=True)
        self.assertEqual(r.covariance.shape, (4, 3, 3))
        for k in range(4):
            np.testing.assert_allclose(r.covariance[k], k / w * np.eye(3), atol=1e-12)
        self.assertIsNone(rotkit.average_graph(i, j, edge_rotations(truth, i, j), method="spanning-tree").covariance)


if __name__ == "__main__":
    unittest.main()
