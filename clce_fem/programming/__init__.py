"""Simulating the programming of a fibre (stretch, stretch-twist, inflate and hold) and comparing
it with the paper's assumed director profile."""
