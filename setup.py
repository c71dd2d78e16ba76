"""Build the fast low-level C library against the installed mujoco wheel's headers and library.

Everything else about the package lives in pyproject.toml. The library is loaded with ctypes
(tsl_rl/control/fast.py), so it has no Python module init; it links libmujoco by its soname,
which `import mujoco` has already loaded when the library is opened.
"""

import os

import mujoco
from setuptools import Extension, setup


def _fastll() -> Extension:
    root = os.path.dirname(mujoco.__file__)
    lib = sorted(f for f in os.listdir(root) if f.startswith("libmujoco.so"))[0]
    return Extension(
        "tsl_rl.control._fastll",
        sources=["tsl_rl/control/_fastll.c"],
        include_dirs=[os.path.join(root, "include")],
        library_dirs=[root],
        extra_compile_args=["-O2", "-std=c99"],
        extra_link_args=[f"-l:{lib}"],
    )


setup(ext_modules=[_fastll()])
