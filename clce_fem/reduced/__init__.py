"""The reduced models: membrane balloon, thick-wall tube, Rivlin's exact tube, their pressure paths
and studies (NumPy/SciPy only)."""
