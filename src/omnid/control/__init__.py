"""The Omnid controllers (the paper's "Omnid Behaviors and Control"), pure and deterministic.

Every controller's ``step()`` is a function of its inputs (measurements, time, config) and of the
state its object declares; no I/O, no clocks, no globals, so a recorded session replays to the
same commands.
"""
