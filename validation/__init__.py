"""The validation suite: checks of the models against exact solutions, each other and the paper
(``python -m validation.run_all``)."""
