"""The models: the full multibody vehicle on Exudyn (the only package that builds Exudyn items)
and the reduced planar model."""
