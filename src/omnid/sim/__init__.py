"""Simulation of the Omnid's hardware: firmware emulators behind pseudo-terminals."""
