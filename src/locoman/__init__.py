"""locoman: coordinating locomotion and manipulation of nonholonomic mobile manipulators."""

from locoman.errors import LocomanError
from locoman.model.parameters import LABMATE, PlatformParameters

__version__ = "0.1.0"

__all__ = ["LABMATE", "LocomanError", "PlatformParameters", "__version__"]
