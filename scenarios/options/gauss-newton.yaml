# IPOPT with the Gauss–Newton Hessian: the exact Hessian of the objective and
# of the footprint rows, without the dynamics rows' curvature (their
# multipliers vanish with τ_ext).  About twice as fast as the exact Hessian on
# the front kick; same solutions.  Tracking objective only.
solver: {hessian: gauss-newton}
