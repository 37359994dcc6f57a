"""Landing dispersion: Monte Carlo of landings, guided and unguided, and their statistics."""
