"""Perception: the robot's model of itself, depth space, skeletons and gestures, contact."""
