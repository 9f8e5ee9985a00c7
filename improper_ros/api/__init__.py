"""The public Python API (re-exported by improper_ros): learners, learning and evaluating mixtures."""
