"""Instruments for comparing the lighting models (no Qt): lobes, albedo curves, image
comparisons, and their matplotlib figures."""
