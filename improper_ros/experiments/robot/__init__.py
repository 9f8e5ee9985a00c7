"""Studies of the diff-drive robot: the follower rule, fixed and learned mixtures on its twin."""
