"""The robot as a model: parameters, URDF generation and loading, coordinates, constraints,
manipulability and the reference point.  Imports nothing else of locoman but ``errors``."""
