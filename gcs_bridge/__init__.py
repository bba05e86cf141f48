"""The ground station: links, CLI, Zenoh bus and advisory endpoint.

``__version__`` is looked up when first asked for: ``importlib.metadata`` costs a tenth of a
second, which every ``wildfire-gcs vehicle`` a run spawns would otherwise pay at start.
"""

from typing import Any


def __getattr__(name: str) -> Any:
    if name != "__version__":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        found = version("wildfire-teaming")
    except PackageNotFoundError:  # running from a source tree without installing
        found = "0.0.0+source"
    globals()["__version__"] = found
    return found
