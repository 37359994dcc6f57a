"""parafoil_sim.node."""
