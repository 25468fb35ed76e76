"""psng: point-source non-Gaussianity in CMB maps.

A reproduction of Argüeso et al., "Statistical analysis of undetected point sources in CMB maps"
(MNRAS 2006, astro-ph/0609348).  Where each subpackage and module lives and what it may import:
``docs/architecture.md``; the models and their derivations: ``docs/models.md``; every public
name: ``docs/api.md``.
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
