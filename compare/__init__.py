"""Damping identifiers, analytic approximations and the cross-validation layer."""
