"""gcs_bridge package."""
