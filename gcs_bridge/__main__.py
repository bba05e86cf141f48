"""``python -m gcs_bridge`` is ``wildfire-gcs``."""

import sys

from gcs_bridge.cli import main

sys.exit(main())
