"""ebcage."""
