"""Names of the two materials every strip result is run on, written into the artifacts.

They live here, not with the plots, because the simulations write them: a rule's code
digest covers what its script imports, and a plot edit must not rerun a simulation.
"""

MODEL_LABEL = "identified model"
VIRTUAL_LABEL = "virtual experiment (truth material)"
