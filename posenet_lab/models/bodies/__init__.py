"""Convolutional bodies of a network block, one module per block kind, each registered in :data:`BODIES`.

Every module of this package is imported here, so adding a block kind is adding one file that defines a
:class:`Body` subclass decorated with ``@BODIES.register("<kind>")`` (see :mod:`.base` for the contract).
"""

from posenet_lab.registry import import_submodules

from .base import BODIES, Body
from .conv import ConvStack
from .dense import DenseStack
from .residual import ResidualStack

import_submodules(__name__)

__all__ = ["BODIES", "Body", "ConvStack", "DenseStack", "ResidualStack"]
