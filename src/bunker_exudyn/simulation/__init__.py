"""Running a model: solver settings, the runner and recorder, settling, stopping, the energy
account, the Study (one scenario) and the stepping API."""
