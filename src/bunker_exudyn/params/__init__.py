"""Parameters as data (the floor with io/): the vehicle, soils and terrains, loaded from TOML into
validated frozen dataclasses, converted once to ROS REP 103 at load. Imports nothing above it."""
