"""What runs write and read back: CSV tables and checkpoints.

Examples
--------
>>> from clce_fem.output.tables import COLUMNS
>>> COLUMNS[:3]
('pressure_kPa', 'length_strain', 'diameter_strain')
"""
