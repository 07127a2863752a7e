"""The model: run parameters, the paper's data, the neo-classical energy, the director
minimisation, Gent's finite extensibility, re-referenced networks and the compiled kernel (NumPy
only)."""
