"""Build the compiled low levels against the installed wheels' headers and libraries.

Everything else about the package lives in pyproject.toml. Both libraries are loaded with ctypes
(tsl_rl/control/fast.py, fast_tsid.py), so they have no Python module init; they link libmujoco
(and libpinocchio_default) by soname, which `import mujoco` (and `import pinocchio`) have already
loaded when the library is opened.

- `_fastll` (C): the planar gait + feedback linearization + ticks, against mujoco's headers.
- `_fasttsid` (C++17): Digit's 3D gait + TSID + ticks, against pinocchio's C++ API (the
  `libpinocchio` wheel that `pin` installs), Eigen (`cmeel-eigen`), ProxQP's header-only dense
  solver (`proxsuite`) and eiquadprog's active-set solver (`eiquadprog`, libeiquadprog, which
  fast_tsid.py loads before the library); pyproject.toml's build requirements bring all four.
"""

import os
import shutil
import sys
from pathlib import Path

import mujoco
from setuptools import Extension, setup

# compile definitions pinocchio's CMake config (lib/cmake/pinocchio) requires of its users
PINOCCHIO_DEFINES = [("BOOST_MPL_LIMIT_LIST_SIZE", "30"), ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                     ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None), ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
                     ("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None), ("NDEBUG", None)]


def _mujoco() -> tuple[str, str]:
    root = os.path.dirname(mujoco.__file__)
    return root, sorted(f for f in os.listdir(root) if f.startswith("libmujoco.so"))[0]


def _fastll() -> Extension:
    root, lib = _mujoco()
    return Extension(
        "tsl_rl.control._fastll",
        sources=["tsl_rl/control/_fastll.c"],
        include_dirs=[os.path.join(root, "include")],
        library_dirs=[root],
        extra_compile_args=["-O2", "-std=c99"],
        extra_link_args=[f"-l:{lib}"],
    )


def _cmeel_prefix() -> Path:
    """The cmeel prefix holding pinocchio's, Eigen's and proxsuite's headers; a clear error names
    what is missing."""
    need = {"pinocchio/multibody.hpp": "libpinocchio (installed by pin==4.1.0)",
            "eigen3/Eigen/Core": "cmeel-eigen", "proxsuite/proxqp/dense/dense.hpp": "proxsuite",
            "eiquadprog/eiquadprog-fast.hpp": "eiquadprog"}
    for entry in sys.path:
        prefix = Path(entry) / "cmeel.prefix"
        if (prefix / "include" / "pinocchio").is_dir():
            missing = [f"{h} (from {pkg})" for h, pkg in need.items() if not (prefix / "include" / h).exists()]
            if missing:
                raise RuntimeError(f"building _fasttsid: missing headers under {prefix / 'include'}: {missing}")
            for lib in ("libpinocchio_default.so", "libeiquadprog.so"):
                if not (prefix / "lib" / lib).exists():
                    raise RuntimeError(f"building _fasttsid: {prefix / 'lib' / lib} not found")
            return prefix
    raise RuntimeError("building _fasttsid: no cmeel.prefix with pinocchio's C++ headers on sys.path "
                       f"({need['pinocchio/multibody.hpp']}); pyproject.toml's build requirements install it")


def _fasttsid() -> Extension:
    cxx = os.environ.get("CXX", "c++").split()[0]
    if shutil.which(cxx) is None:
        raise RuntimeError(f"building _fasttsid needs a C++17 compiler; {cxx!r} not found (set CXX or install g++)")
    root, lib = _mujoco()
    prefix = _cmeel_prefix()
    return Extension(
        "tsl_rl.control._fasttsid",
        sources=["tsl_rl/control/_fasttsid.cpp"],
        depends=["tsl_rl/control/_gait_poly.h"],
        include_dirs=[str(prefix / "include"), str(prefix / "include" / "eigen3"), os.path.join(root, "include")],
        define_macros=PINOCCHIO_DEFINES,
        library_dirs=[str(prefix / "lib"), root],
        libraries=["pinocchio_default", "eiquadprog"],
        # -g0: without debug info (Python's CFLAGS add -g) the library is 0.9 MB instead of 114 MB,
        # which a Ray job's working_dir upload (100 MB limit) could not carry
        extra_compile_args=["-O3", "-std=c++17", "-g0"],
        extra_link_args=[f"-l:{lib}"],
        language="c++",
    )


# TSL_RL_EXTENSIONS=_fastll builds only the named extensions (comma-separated; default both), e.g.
# bench/worktrees.sh building an older commit's _fastll.c with `python <this file> build_ext --inplace`
BUILDERS = {"_fastll": _fastll, "_fasttsid": _fasttsid}
_names = [n for n in os.environ.get("TSL_RL_EXTENSIONS", ",".join(BUILDERS)).split(",") if n]
_unknown = sorted(set(_names) - set(BUILDERS))
if _unknown:
    raise ValueError(f"TSL_RL_EXTENSIONS: unknown extensions {_unknown}; expected names from {sorted(BUILDERS)}")
setup(ext_modules=[BUILDERS[n]() for n in _names])
