"""The ground station: links, CLI, Zenoh bus and advisory endpoint."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("wildfire-teaming")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0.0.0+source"
