"""terramechanics package."""
