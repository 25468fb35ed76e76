"""The compiled part of psng (everything else is in pyproject.toml): the moments kernel
src/psng/_moments.c.  It is optional: without a C compiler psng installs and runs with the numpy
version of the same computation (psng.filters.statistics._moments_numpy), slower."""

import sys

from setuptools import Extension, setup

# No contraction of a * b + c into a fused multiply-add: the sums round the same on every machine.
FLAGS = [] if sys.platform == "win32" else ["-O3", "-ffp-contract=off"]

setup(ext_modules=[Extension("psng.filters._moments", ["src/psng/filters/_moments.c"], extra_compile_args=FLAGS, optional=True)])
