"""Balance and interaction (seed 003): centre of mass and ZMP, the admittance layer, transparency."""
