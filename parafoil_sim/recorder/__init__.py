"""parafoil_sim.recorder."""
