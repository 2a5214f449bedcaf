"""Short-term collision avoidance: the branching-course MPC (Papers F, H, I) and
the dynamic window (Papers A, D). Pure numpy: no clock, no I/O."""
