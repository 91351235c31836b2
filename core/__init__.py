"""courtside's headless engine: numpy arrays in, frozen dataclasses out, no Qt."""

__version__ = "0.1.0"
