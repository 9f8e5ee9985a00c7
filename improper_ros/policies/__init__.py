"""Base controllers as plain python: queue schedulers, LQR gains."""
