"""Files in and out: results (HDF5 with provenance) and recorded inputs."""
