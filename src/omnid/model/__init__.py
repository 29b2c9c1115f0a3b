"""The paper's robot model: pure functions and small frozen classes on numpy arrays.

Units are SI and angles radians throughout; frames follow docs/conventions.md.
"""
