"""improper_ros: learn online how to mix the controllers a robot already has."""
