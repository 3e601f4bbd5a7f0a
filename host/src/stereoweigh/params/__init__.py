"""Parameter sets: the schema (generated), the container and the set."""
