"""Build of sparky's C extension: libsparky compiled in, in both precisions.

The library's sources (lib/src, the repository's, one directory up) are
compiled into the extension, so `pip install python/` needs nothing built
before.  libsparky_f32 is the same sources with SPARKY_SINGLE: each is
compiled through a one-line wrapper written into the build directory (the
two objects of one source must not share a name).  The flags that fix the
library's floating-point results are the Makefile's (-O2, no contraction).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
ROOT = Path(os.environ.get("SPARKY_SOURCE_ROOT", HERE.parent)).resolve()
LIB_SRC = sorted((ROOT / "lib" / "src").glob("*.c"))
# The motor controller's core, as sparky-fw links it (double), for sparky.can's
# simulated node.
FW_SRC = sorted((ROOT / "firmware" / "core").glob("*.c")) + [ROOT / "firmware" / "proto" / "sparky_can.c"]
FW_INC = [ROOT / "firmware" / d for d in ("core", "proto", "params")]
DATA = [ROOT / "data" / "sparky.params", ROOT / "data" / "sparky.dbc"]
CFLAGS = ["-std=c11", "-O2", "-ffp-contract=off", "-fno-math-errno", "-Wall", "-Wextra", "-Wconversion",
          "-Wdouble-promotion", "-Wshadow"]

if not LIB_SRC:
    raise SystemExit(f"sparky: no library sources under {ROOT / 'lib' / 'src'} "
                     "(build from the source tree, or set SPARKY_SOURCE_ROOT)")


def f32_wrappers(out_dir: Path) -> list[str]:
    """One `#include` of each library source with SPARKY_SINGLE, in out_dir."""
    out_dir.mkdir(parents=True, exist_ok=True)
    names = []
    for src in LIB_SRC:
        wrapper = out_dir / f"f32_{src.name}"
        text = f'#define SPARKY_SINGLE 1\n#include "{src}"\n'
        if not wrapper.exists() or wrapper.read_text() != text:
            wrapper.write_text(text)
        names.append(str(wrapper))
    return names


class BuildExt(build_ext):
    def build_extensions(self) -> None:
        wrappers = f32_wrappers(Path(self.build_temp) / "f32")
        for ext in self.extensions:
            if ext.name == "sparky._core":
                ext.sources = ext.sources + wrappers
        super().build_extensions()


class BuildPy(build_py):
    """Ship data/sparky.params and data/sparky.dbc (the one copy) as package data."""

    def run(self) -> None:
        super().run()
        target = Path(self.build_lib) / "sparky" / "data"
        target.mkdir(parents=True, exist_ok=True)
        for f in DATA:
            shutil.copyfile(f, target / f.name)


def lib_version() -> str:
    """SPARKY_VERSION_STRING of the library's header: the package's version."""
    header = (ROOT / "lib" / "include" / "sparky" / "sparky.h").read_text()
    for line in header.splitlines():
        if line.startswith("#define SPARKY_VERSION_STRING"):
            return line.split('"')[1]
    raise SystemExit("sparky: no SPARKY_VERSION_STRING in sparky.h")


core = Extension(
    "sparky._core",
    sources=["src/sparky/_core.c", "src/sparky/_kernels.c", "src/sparky/_kernels_f32.c",
             "src/sparky/_fwsim.c"] + [str(p) for p in LIB_SRC + FW_SRC],
    include_dirs=[str(ROOT / "lib" / "include")] + [str(d) for d in FW_INC]
    + [numpy.get_include()],
    extra_compile_args=CFLAGS,
)

# SPARKY_PY_BUILD_DIR (make python sets it): setuptools' build and egg-info
# directories there, not in the source tree.
OUT = os.environ.get("SPARKY_PY_BUILD_DIR")
OPTIONS = {"build": {"build_base": f"{OUT}/setuptools"}, "egg_info": {"egg_base": OUT}} if OUT else {}
if OUT:
    Path(OUT).mkdir(parents=True, exist_ok=True)

setup(version=lib_version(), ext_modules=[core], options=OPTIONS,
      cmdclass={"build_ext": BuildExt, "build_py": BuildPy})
