"""Shared test helpers: a brute-force GR(1) solver, a random spec generator and a
translation of specs to omega (the reference solver)."""
