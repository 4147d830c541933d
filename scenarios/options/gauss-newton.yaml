# IPOPT with the Gauss–Newton Hessian alone: the exact Hessian of the
# objective and of the footprint rows, without the dynamics rows' curvature.
# The NLP is the same; where the dynamics' multipliers are large (a motion
# the body cannot perform) it converges only linearly, and unlike the
# default ("auto") no exact Hessian takes over when it stalls
# (docs/conversion.md, "Solve").  Tracking objective only.
solver: {hessian: gauss-newton}
