"""The simulated cell: the arm's true dynamics and its joint controller."""
