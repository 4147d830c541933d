# IPOPT with the exact Hessian from the first iteration (the default "auto"
# starts with Gauss–Newton and hands over to the exact Hessian only when
# that stalls; docs/conversion.md, "Solve").
solver: {hessian: exact}
