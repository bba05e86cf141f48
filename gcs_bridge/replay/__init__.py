"""``wildfire-gcs replay``: a run folder as an animation of fire, belief, drones and drops.

Layers, each importing only those before it: :mod:`~gcs_bridge.replay.errors` (the one
error), :mod:`~gcs_bridge.replay.csvrows` (CSV rows with their columns checked),
:mod:`~gcs_bridge.replay.tracks` (drone tracks from tracks.csv or timeline.csv),
:mod:`~gcs_bridge.replay.run_folder` (reading and checking a run folder),
:mod:`~gcs_bridge.replay.frames` (what each frame shows, as data), :mod:`~gcs_bridge.replay.draw`
(one matplotlib figure redrawn per frame) and :mod:`~gcs_bridge.replay.movie` (GIF or MP4).
Colours and map coordinates are :mod:`gcs_bridge.mapdraw`'s, shared with the run's final
pictures. Anything wrong with the input is a :class:`ReplayError` with a one-line message.
"""

from gcs_bridge.replay.errors import ReplayError
from gcs_bridge.replay.frames import Frame, frames, make_frame
from gcs_bridge.replay.movie import render
from gcs_bridge.replay.run_folder import RunFolder, load_run

__all__ = ["Frame", "ReplayError", "RunFolder", "frames", "load_run", "make_frame", "render"]
