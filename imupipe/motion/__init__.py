"""Phases of a sit-to-stand trial, the motion generator theta and its monotone version."""
