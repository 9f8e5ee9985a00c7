"""Contextual mixtures softmax(Theta f(s)) against the best stationary mixture."""
