"""dsh: Dynamic Schema Hierarchies for robots."""

from dsh import _core

__version__: str = _core.__version__
