"""Analysis on top of runs: derived quantities, closed forms, checks, the paper's statements and
parameter sweeps."""
