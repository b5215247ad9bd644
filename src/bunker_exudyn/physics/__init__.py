"""Physics: pure laws and geometry (terramechanics, belt, roller-belt contact, motor, rotations),
each written once and compiled where it is defined. Reads parameter records from params/;
knows nothing of Exudyn."""
