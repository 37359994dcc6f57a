"""parafoil_sim.study."""
