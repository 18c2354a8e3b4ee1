"""Recording runs to MCAP files and reading them back (``Runtime.record``, ``dsh replay``)."""

from dsh.record.recorder import Recorder

__all__ = ["Recorder"]
