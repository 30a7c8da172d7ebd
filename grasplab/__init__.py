"""grasplab: a web lab for grasp and slip control of a simulated IH2-style hand.

The package's parts live in the checkout's top-level folders (app/, sim/, controllers/,
static/); the build maps them into this namespace (pyproject's package-dir), and the links
beside this file do the same for a checkout used in place.
"""

from __future__ import annotations

from importlib import metadata

try:
    __version__ = metadata.version("grasplab")
except metadata.PackageNotFoundError:  # a checkout that was never installed
    __version__ = "0+unknown"
