"""The pick-and-place task: a context of typed dependencies, a generic state machine, its states
and the targets computed from the world."""
