"""The reduced models: membrane balloon, thick-wall tube, Rivlin's exact tube, their pressure paths
and studies (NumPy/SciPy only).

Examples
--------
>>> from clce_fem.model.params import make_case
>>> from clce_fem.reduced.thickwall import equilibrium
>>> round(equilibrium(make_case("circumferential"), 30.0)["diameter_strain"], 4)
0.0754
"""
