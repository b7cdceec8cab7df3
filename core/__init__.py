"""gazeintent: gaze-based intention prediction for cooperative handheld robots.

Plugin authors need :data:`hookimpl` and the role base classes in :mod:`gazeintent.roles`.
"""

from gazeintent.hookspecs import hookimpl

__all__ = ["__version__", "hookimpl"]
__version__ = "0.1.0"
