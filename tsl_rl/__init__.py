"""tsl-rl: TorchRL experiments for hierarchical bipedal locomotion (README.md; its Layout gives the imports)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("tsl-rl")
except PackageNotFoundError:  # run from a source tree that was never pip-installed
    __version__ = "unknown"
