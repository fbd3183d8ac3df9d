"""pip's entry to rotkit's Python package: CMake builds the extension.

`pip install --no-build-isolation .` (see python/README.md) runs this: CMake
configures the repository with only the bindings (no tests, benchmarks or
command line; rotkit's libraries static, so the installed extension needs no
build tree), builds the target rotkit_python, and the package is python/rotkit
as CMake lays it out in the build folder (__init__.py configured with the
version) plus the extension.

Environment:
  ROTKIT_CMAKE_BUILD_DIR  a CMake build folder to use. One that is already
                          configured (a developer's build/) is reused as it
                          is: only rotkit_python is built there, with its own
                          options. Default: a folder under setuptools' build_temp.
  CMAKE_ARGS              more arguments for a fresh configure
                          (e.g. -DCMAKE_CXX_COMPILER_LAUNCHER=ccache).
  CMAKE_BUILD_PARALLEL_LEVEL  parallel jobs (default: the CPU count).
  ROTKIT_BUILD_BASE       setuptools' own build folder (default build-python/,
                          beside the checkout's build/; its egg-info goes there too).
"""

import os
import re
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))
# setuptools' build/ would mix with a CMake build/ of the checkout, and its
# rotkit.egg-info would land in the source tree: both go to one folder.
BUILD_BASE = os.path.abspath(os.environ.get("ROTKIT_BUILD_BASE") or os.path.join(ROOT, "build-python"))
os.makedirs(BUILD_BASE, exist_ok=True)


def project_version():
    with open(os.path.join(ROOT, "CMakeLists.txt")) as f:
        match = re.search(r"project\(rotkit\s+VERSION\s+([0-9.]+)", f.read())
    if not match:
        raise RuntimeError("no `project(rotkit VERSION ...)` in CMakeLists.txt")
    return match.group(1)


class CMakeExtension(Extension):
    """The extension rotkit._rotkit, built by CMake (no sources for setuptools)."""

    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def run(self):
        for ext in self.extensions:
            self.build_cmake(ext)

    def build_cmake(self, ext):
        build_dir = os.environ.get("ROTKIT_CMAKE_BUILD_DIR") or os.path.join(os.path.abspath(self.build_temp), "cmake")
        build_dir = os.path.abspath(build_dir)
        if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")):
            os.makedirs(build_dir, exist_ok=True)
            configure = [
                "cmake", "-S", ROOT, "-B", build_dir,
                "-DCMAKE_BUILD_TYPE=Release",
                "-DBUILD_SHARED_LIBS=OFF",  # the extension carries rotkit's code: no librotkit_*.so to find
                "-DROTKIT_BUILD_PYTHON=ON",
                "-DROTKIT_BUILD_TESTS=OFF",
                "-DROTKIT_BUILD_BENCHMARKS=OFF",
                "-DROTKIT_BUILD_CLI=OFF",
                f"-DPython_EXECUTABLE={sys.executable}",  # the interpreter pip runs: the one it installs for
            ] + shlex.split(os.environ.get("CMAKE_ARGS", ""))
            self.announce("configuring: " + " ".join(configure), level=2)
            subprocess.check_call(configure)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL") or str(os.cpu_count() or 1)
        subprocess.check_call(["cmake", "--build", build_dir, "--target", "rotkit_python", "-j", jobs])

        package_dir = os.path.join(build_dir, "python", "rotkit")
        built = [f for f in os.listdir(package_dir) if f.startswith("_rotkit") and f.endswith(".so")]
        suffix = os.path.splitext(self.get_ext_filename(ext.name))[0].split(".", 1)[-1]
        matching = [f for f in built if f.startswith("_rotkit." + suffix)]
        if len(matching) != 1:
            raise RuntimeError(f"{package_dir} has {built}, none built for this interpreter "
                               f"(_rotkit.{suffix}.so): was the build folder configured for another python?")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(os.path.join(package_dir, matching[0]), target)
        # The Python modules as CMake lays them out (__init__.py carries the
        # version): they replace build_py's copies of the sources.
        for name in os.listdir(package_dir):
            if name.endswith(".py"):
                shutil.copyfile(os.path.join(package_dir, name), os.path.join(os.path.dirname(target), name))


setup(
    version=project_version(),
    packages=["rotkit"],
    package_dir={"rotkit": "python/rotkit"},
    ext_modules=[CMakeExtension("rotkit._rotkit")],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
    options={"build": {"build_base": BUILD_BASE}, "egg_info": {"egg_base": BUILD_BASE}},
)
