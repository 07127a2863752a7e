"""The model: run parameters, the paper's data, the neo-classical energy, the director
minimisation, Gent's finite extensibility, re-referenced networks and the compiled kernel (NumPy
only).

Examples
--------
>>> from clce_fem.model.params import make_case
>>> make_case("twisted").material.mu
370.0
"""
