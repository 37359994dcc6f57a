"""The deploy envelope: the lowest safe deploy altitude over a grid of deployment conditions."""
