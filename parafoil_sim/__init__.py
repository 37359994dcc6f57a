"""parafoil_sim: the opening of a ram-air parafoil, simulated in real time and offline."""
