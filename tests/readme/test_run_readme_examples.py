#!/usr/bin/python3
"""The README example runner itself (ctest readme.runner): it fails on a command that
fails, checks a documented exit status and message, keeps sections apart, requires a
reason to skip, and skips ../shared examples when the shared data is absent. It runs on
small fixture READMEs with a stand-in `rotkit`, so it needs no build."""
import os
import subprocess
import sys
import tempfile
import textwrap
import unittest

RUNNER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "run_readme_examples.py")


class RunnerTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.bin = os.path.join(self.dir.name, "bin")
        os.makedirs(self.bin)
        rotkit = os.path.join(self.bin, "rotkit")
        with open(rotkit, "w") as f:
            f.write("#!/bin/sh\nif [ \"$1\" = bad ]; then echo 'x.csv:3: bad row' >&2; exit 2; fi\necho \"$@\"\n")
        os.chmod(rotkit, 0o755)
        os.makedirs(os.path.join(self.dir.name, "data"))

    def tearDown(self):
        self.dir.cleanup()

    def run_readme(self, text, *extra):
        readme = os.path.join(self.dir.name, "README.md")
        with open(readme, "w") as f:
            f.write(textwrap.dedent(text))
        return subprocess.run([sys.executable, RUNNER, "--readme", readme, "--bin-dir", self.bin,
                               "--shared-data", os.path.join(self.dir.name, "no-shared"), *extra],
                              capture_output=True, text=True)

    def test_passing_examples_with_documented_exits_and_separate_sections(self):
        r = self.run_readme("""\
            ## One
            ```sh
            rotkit generate -o f.txt > f.txt && test -s f.txt
            rotkit bad input            # exit 2: bad row
            rotkit long \\
                line
            ```
            ## Two
            ```sh
            test ! -e f.txt
            ```
            """)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("4 commands ran", r.stdout)
        self.assertIn("README.md:5: rotkit long line", r.stdout)  # a continued line is one command

    def test_a_failing_command_fails_and_names_its_line(self):
        r = self.run_readme("""\
            ## One
            ```sh
            rotkit fine
            rotkit bad input
            ```
            """)
        self.assertEqual(r.returncode, 1)
        self.assertIn("README.md:4: rotkit bad input", r.stderr)
        self.assertIn("exit status 2, expected 0", r.stderr)
        self.assertIn("x.csv:3: bad row", r.stderr)

    def test_a_wrong_documented_message_fails(self):
        r = self.run_readme("""\
            ```sh
            rotkit bad input   # exit 2: something else
            ```
            """)
        self.assertEqual(r.returncode, 1)
        self.assertIn("standard error lacks 'something else'", r.stderr)

    def test_skips_need_a_reason_and_are_listed(self):
        r = self.run_readme("""\
            <!-- readme-test: skip -->
            ```sh
            false
            ```
            """)
        self.assertEqual(r.returncode, 2)
        self.assertIn("needs a reason", r.stderr)
        r = self.run_readme("""\
            <!-- readme-test: skip: takes an hour -->
            ```sh
            false
            ```
            ```sh
            rotkit ok
            ```
            """)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("skipped: takes an hour", r.stdout)

    def test_shared_data_examples_skip_clearly_when_absent(self):
        r = self.run_readme("""\
            ```sh
            rotkit fit ../shared/data/point-clouds/bun0.pcd
            ```
            ```sh
            rotkit ok
            ```
            """)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("skipped: needs ../shared/data, which is absent", r.stdout)

    def test_python_blocks_skip_without_the_package_and_fail_when_they_fail(self):
        r = self.run_readme("""\
            ```python
            raise SystemExit(3)
            ```
            ```sh
            rotkit ok
            ```
            """)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("the Python package is not built", r.stdout)
        package = os.path.join(self.dir.name, "py", "rotkit")
        os.makedirs(package)
        open(os.path.join(package, "__init__.py"), "w").close()
        r = self.run_readme("""\
            ```python
            import rotkit
            raise SystemExit(3)
            ```
            """, "--python-dir", os.path.join(self.dir.name, "py"))
        self.assertEqual(r.returncode, 1)
        self.assertIn("exit status 3, expected 0", r.stderr)


class SamplesTest(unittest.TestCase):
    """data/samples' synthetic files are what scripts/make_readme_samples.py makes."""

    def test_shipped_samples_are_reproduced_by_their_script(self):
        checkout = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        names = ["tum_groundtruth.txt", "tum_estimate.txt", "kitti_groundtruth.txt", "kitti_estimate.txt",
                 "kitti_times.txt", "keyframes.csv"]
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([sys.executable, os.path.join(checkout, "scripts", "make_readme_samples.py"), out],
                           check=True)
            self.assertEqual(sorted(os.listdir(out)), sorted(names))
            for name in names:
                with open(os.path.join(out, name)) as made, open(os.path.join(checkout, "data", "samples", name)) as shipped:
                    self.assertEqual(made.read(), shipped.read(), name)


if __name__ == "__main__":
    unittest.main()
