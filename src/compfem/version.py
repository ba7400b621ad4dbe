"""compfem's version: the package's __version__, which a result's scene tables record."""

__version__ = "0.1.0"
