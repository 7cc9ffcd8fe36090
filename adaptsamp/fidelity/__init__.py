"""Fidelity: the reference study's findings, each tested on a study's results."""
