#!/usr/bin/python3
"""Runs every shell and Python example of README.md as written (ctest readme.examples).

Usage: run_readme_examples.py --readme README.md --bin-dir DIR [--python-dir DIR]
                              [--shared-data DIR] [--list] [--timeout S]

What runs: every fenced block opened by ```sh, ```bash or ```python, in the order of the
README. Each `## ` section gets a fresh scratch folder (the examples of a section may use
the files made by the section's earlier examples; no section sees another's), holding a
symbolic link `data` to the checkout's data/ (the bundled samples, as from a clone) and,
beside the folder, `../shared` pointing to the shared data when it is present. PATH
starts with --bin-dir (the built `rotkit`), PYTHONPATH is --python-dir (the built
package).

A shell block is run command by command with bash (a command is a line, with the lines
a trailing backslash continues); each must exit 0 unless its trailing comment says
otherwise, as the "Input rules" section writes them:
    COMMAND   # exit N          exit status N
    COMMAND   # exit N: TEXT    ... and TEXT in its standard error
    COMMAND   # raises NAME     (python3 -c) exit 1 and NAME in its standard error
A Python block runs as one program (python3 -), which must exit 0.

A block opts out with an HTML comment (invisible on the rendered page) on the line just
before its fence, saying why; a reason is required:
    <!-- readme-test: skip: installs Debian packages and builds everything -->
A block that names ../shared is skipped, with a message, when the shared data is absent.
Python blocks (and shell commands that import rotkit) are skipped, with a message, when
the package is not built.

Exit status: 0 when every example that ran behaved as documented (skips are listed),
1 otherwise, 2 for a README this script cannot read (a marker without a reason, an
unterminated block). Every failure names README.md:LINE, the command, its exit status
and its standard error.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

FENCE_LANGUAGES = {"sh": "sh", "bash": "sh", "console": None, "python": "python"}
MARKER = re.compile(r"^\s*<!--\s*readme-test:\s*(\w[\w-]*)\s*(?::\s*(.*?))?\s*-->\s*$")
EXPECT = re.compile(r"\s#\s+(exit\s+(\d+)(?::\s*(.*))?|raises\s+(\w+))\s*$")


class ReadmeError(Exception):
    pass


class Example:
    def __init__(self, section, language, line, lines, skip_reason):
        self.section = section
        self.language = language
        self.line = line          # README line of the first line of the block's body
        self.lines = lines        # the body
        self.skip_reason = skip_reason

    def needs_shared(self):
        return any("../shared" in text for text in self.lines)

    def commands(self):
        """Shell commands: (README line, text, expected exit, expected stderr text)."""
        out = []
        pending, start = [], 0
        for offset, text in enumerate(self.lines):
            if not pending:
                start = self.line + offset
                if not text.strip() or text.lstrip().startswith("#"):
                    continue
            if text.endswith("\\"):
                pending.append(text[:-1])
                continue
            pending.append(text)
            command = " ".join(part.strip() for part in pending)
            pending = []
            expected_exit, expected_err = 0, ""
            match = EXPECT.search(command)
            if match and match.group(2) is not None:
                expected_exit, expected_err = int(match.group(2)), (match.group(3) or "").strip()
            elif match and match.group(4):
                expected_exit, expected_err = 1, match.group(4)
            out.append((start, command, expected_exit, expected_err))
        if pending:
            raise ReadmeError("README.md:%d: the block ends inside a continued line" % start)
        return out


def parse(readme_path):
    with open(readme_path, encoding="utf-8") as f:
        text = f.read().split("\n")
    examples = []
    section = "(top)"
    previous = ""
    i = 0
    while i < len(text):
        line = text[i]
        if line.startswith("## "):
            section = line[3:].strip()
        fence = re.match(r"^```\s*([\w-]*)\s*$", line)
        if fence:
            language = FENCE_LANGUAGES.get(fence.group(1))
            start = i + 1
            j = start
            while j < len(text) and not text[j].startswith("```"):
                j += 1
            if j == len(text):
                raise ReadmeError("README.md:%d: the block opened here is never closed" % (i + 1))
            marker = MARKER.match(previous)
            skip_reason = None
            if marker:
                kind, reason = marker.group(1), (marker.group(2) or "").strip()
                if kind != "skip":
                    raise ReadmeError("README.md:%d: unknown marker readme-test: %s (only 'skip: REASON')" % (i, kind))
                if not reason:
                    raise ReadmeError("README.md:%d: 'readme-test: skip' needs a reason after a colon" % i)
                skip_reason = reason
            if language:
                examples.append(Example(section, language, start + 1, text[start:j], skip_reason))
            previous = ""
            i = j + 1
            continue
        if line.strip():
            previous = line
        i += 1
    return examples


def section_folder(root, section, made):
    name = re.sub(r"[^A-Za-z0-9]+", "-", section).strip("-").lower() or "top"
    if name not in made:
        made[name] = os.path.join(root, "clone-" + name)
        os.makedirs(made[name])
    return made[name]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--readme", required=True)
    ap.add_argument("--bin-dir", required=True, help="folder of the built rotkit")
    ap.add_argument("--python-dir", default="", help="folder with the built rotkit Python package")
    ap.add_argument("--shared-data", default="", help="the shared data folder (../shared/data)")
    ap.add_argument("--timeout", type=float, default=120, help="seconds per command")
    ap.add_argument("--list", action="store_true", help="print the examples and exit")
    args = ap.parse_args()

    try:
        examples = parse(args.readme)
        for e in examples:
            if e.language == "sh":
                e.commands()  # syntax errors of the README first
    except ReadmeError as error:
        print(error, file=sys.stderr)
        return 2
    if args.list:
        for e in examples:
            state = "skip: " + e.skip_reason if e.skip_reason else "run"
            print("README.md:%d %s [%s] %s" % (e.line, e.language, e.section, state))
        return 0

    checkout = os.path.dirname(os.path.abspath(args.readme))
    bin_dir = os.path.abspath(args.bin_dir)
    if not os.access(os.path.join(bin_dir, "rotkit"), os.X_OK):
        print("%s/rotkit is not built" % bin_dir, file=sys.stderr)
        return 2
    python_dir = os.path.abspath(args.python_dir) if args.python_dir else ""
    have_python = bool(python_dir) and os.path.exists(os.path.join(python_dir, "rotkit", "__init__.py"))
    shared = os.path.abspath(args.shared_data) if args.shared_data else ""
    have_shared = bool(shared) and os.path.isdir(shared)

    env = dict(os.environ)
    env["PATH"] = bin_dir + os.pathsep + "/usr/bin:/bin"
    env["PYTHONPATH"] = python_dir
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.pop("ROTKIT_BENCH", None)
    env["ROTKIT_SOURCE_DIR"] = checkout
    env["ROTKIT_SHARED_DATA_DIR"] = shared if have_shared else os.path.join(checkout, "..", "shared", "data")
    # In a sanitizer build the instrumented extension needs the runtime preloaded
    # into the interpreter (scripts/sanitize.sh), for python3 only.
    preload = os.environ.get("ROTKIT_PYTHON_TEST_PRELOAD", "")
    env.pop("LD_PRELOAD", None)

    root = tempfile.mkdtemp(prefix="rotkit-readme-")
    # ../shared from every section folder, as from a clone beside the shared data.
    if have_shared:
        os.symlink(os.path.dirname(shared), os.path.join(root, "shared"))
    folders = {}
    failures, skipped, ran = [], [], 0
    started = time.monotonic()
    try:
        for e in examples:
            where = "README.md:%d (%s, %s block)" % (e.line, e.section, e.language)
            if e.skip_reason:
                skipped.append("%s: skipped: %s" % (where, e.skip_reason))
                continue
            if e.needs_shared() and not have_shared:
                skipped.append("%s: skipped: needs ../shared/data, which is absent here (%s)" %
                               (where, shared or "no --shared-data"))
                continue
            if e.language == "python" and not have_python:
                skipped.append("%s: skipped: the Python package is not built (%s)" % (where, python_dir or "none given"))
                continue
            cwd = section_folder(root, e.section, folders)
            if not os.path.lexists(os.path.join(cwd, "data")):
                os.symlink(os.path.join(checkout, "data"), os.path.join(cwd, "data"))
            if e.language == "python":
                jobs = [(e.line, "\n".join(e.lines) + "\n", 0, "")]
            else:
                jobs = e.commands()
            for line, command, expected_exit, expected_err in jobs:
                if e.language == "sh" and "import rotkit" in command and not have_python:
                    skipped.append("README.md:%d: skipped: the Python package is not built (%s)" %
                                   (line, python_dir or "none given"))
                    continue
                ran += 1
                job_env = dict(env)
                script = command
                if preload and e.language == "python":
                    job_env["LD_PRELOAD"] = preload
                    job_env["ASAN_OPTIONS"] = "detect_leaks=0"
                elif preload and "python3" in command:
                    # For the interpreter only (as tests/cli/test_readme_input_rules.cpp does), not bash.
                    script = "export LD_PRELOAD='%s' ASAN_OPTIONS=detect_leaks=0\n%s" % (preload, command)
                argv = ["/usr/bin/python3", "-"] if e.language == "python" else ["bash", "-c", script]
                t0 = time.monotonic()
                try:
                    p = subprocess.run(argv, cwd=cwd, env=job_env, input=command if e.language == "python" else "",
                                       capture_output=True, text=True, errors="replace", timeout=args.timeout)
                    code, out, err = p.returncode, p.stdout, p.stderr
                except subprocess.TimeoutExpired:
                    code, out, err = None, "", "timed out after %g s" % args.timeout
                seconds = time.monotonic() - t0
                shown = command if e.language == "sh" else "(the Python block)"
                problems = []
                if code != expected_exit:
                    problems.append("exit status %s, expected %d" % (code, expected_exit))
                if expected_err and expected_err not in err:
                    problems.append("standard error lacks %r" % expected_err)
                if code == 2 and not err.strip():
                    problems.append("exit 2 without a message")
                if problems:
                    failures.append("README.md:%d: %s\n  %s\n  stdout: %s\n  stderr: %s" %
                                    (line, shown, "; ".join(problems), out.strip()[-800:], err.strip()[-1500:]))
                print("%-5s %5.2fs README.md:%d: %s" % ("ok" if not problems else "FAIL", seconds, line,
                                                       shown if len(shown) < 110 else shown[:107] + "..."))
    finally:
        shutil.rmtree(root, ignore_errors=True)
    for s in skipped:
        print(s)
    print("%d commands ran in %.1f s, %d failed; %d skipped" %
          (ran, time.monotonic() - started, len(failures), len(skipped)))
    for f in failures:
        print(f, file=sys.stderr)
    if ran == 0:
        print("no example ran", file=sys.stderr)
        return 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
