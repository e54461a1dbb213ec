"""Builds the extension module dsp._dsp with the project's CMake (metadata: pyproject.toml).

setuptools' build_ext runs CMake instead of compiling sources itself, so the module is built by
the same CMakeLists as the C++ library, tests and CLI (bindings/python/CMakeLists.txt), for the
interpreter running pip, with only the targets the module needs. CMAKE_BUILD_PARALLEL_LEVEL sets
the build's parallelism (default 2); CMAKE_CXX_COMPILER_LAUNCHER (e.g. ccache) is passed on.
"""

import os
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


class CMakeExtension(Extension):
    def __init__(self, name: str) -> None:
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext: Extension) -> None:
        out_dir = Path(self.get_ext_fullpath(ext.name)).resolve().parent
        build_dir = Path(self.build_temp).resolve() / "cmake"
        args = [
            "-DCMAKE_BUILD_TYPE=Release",
            "-DDSP_BUILD_APP=OFF",
            "-DDSP_BUILD_TESTS=OFF",
            "-DDSP_BUILD_BENCH=OFF",
            "-DDSP_INSTALL=OFF",
            "-DDSP_BUILD_PYTHON=ON",
            "-DDSP_PYTHON_REQUIRED=ON",
            f"-DPython_EXECUTABLE={sys.executable}",
            f"-DDSP_PYTHON_OUTPUT_DIR={out_dir}",
        ]
        launcher = os.environ.get("CMAKE_CXX_COMPILER_LAUNCHER")
        if launcher:
            args.append(f"-DCMAKE_CXX_COMPILER_LAUNCHER={launcher}")
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", "2")
        subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build_dir), *args], check=True)
        subprocess.run(
            ["cmake", "--build", str(build_dir), "--target", "dsp_python", "-j", jobs], check=True
        )


setup(
    ext_modules=[CMakeExtension("dsp._dsp")],
    cmdclass={"build_ext": CMakeBuild},
    # setuptools' own build tree under the (gitignored) CMake build directory of the checkout.
    options={"build": {"build_base": "build/pip"}},
)
