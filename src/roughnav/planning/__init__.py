"""Planning: the pipeline (path, then trajectory), its work budget, and the two stages."""
