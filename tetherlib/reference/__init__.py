"""Independent references the production path is checked against: the dense formulation of the
paper's equations and scipy's ``solve_ivp`` driving the same problem."""
