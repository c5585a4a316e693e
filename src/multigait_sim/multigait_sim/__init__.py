"""multigait simulation: A1 model loading, 1 kHz PD, terrains, randomisation, the sim node."""
