# The paper's objective (eq. 9): J = ∫ ‖τ_ext‖² + ‖s‖² dt only — no tracking
# term — from the captured motion; footprints held as constraints.
objective: paper
solver: {method: ipopt, hessian: exact}
