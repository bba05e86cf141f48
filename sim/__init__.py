"""sim package: the fire world and the simulated vehicles."""

from sim._jit_cache import use_versioned_cache

use_versioned_cache()  # before any kernel of sim or planners is compiled or loaded
