"""parafoil_sim.offline."""
