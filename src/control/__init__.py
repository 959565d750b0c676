"""control: Jacobian guidance, trajectories, adaptive and baseline torque controllers, simulation."""
