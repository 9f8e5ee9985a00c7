"""Offline evaluation of recorded runs: metrics, plots, reports."""
