"""lga: a hexagonal lattice-gas automaton for granular flow and jamming."""

__version__ = "0.2.0"
