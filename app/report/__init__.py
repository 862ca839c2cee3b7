"""The validation report: the paper's figures and checks against flipflow's values."""
