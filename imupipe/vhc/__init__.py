"""Virtual holonomic constraints q_j = phi_j(theta): basis, least-squares fit, contract vhc.json."""
