"""Pure optimisation problem builders (installed as ``rip_opt.formulations``).

numpy in, a solver-ready problem out.  This package imports only numpy, scipy, casadi and cvxpy,
never the rest of rip_opt.
"""
