"""playcall: correct-by-construction play-calling controllers for unmanned vehicles."""

__version__ = "0.1.0.dev0"
__all__ = ["__version__"]
